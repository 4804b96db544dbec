# omni-robot: the OminiAdapt pipeline (cameras, masks, policy, smoothing, safety, robot I/O,
# record/replay, pictures). Uses the runtime's public API only.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio video)
find_package(yaml-cpp REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json 3 REQUIRED)
find_package(CURL REQUIRED)  # the task interpreter's openai backend (task/http_post.cpp)

# Every part registers itself (camera sources, limbs, drivers) from a static object, so the
# parts are an object library: all of its objects reach every binary that links it.
file(GLOB_RECURSE OMNI_ROBOT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM OMNI_ROBOT_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(omni_robot_core OBJECT ${OMNI_ROBOT_SOURCES})
target_include_directories(omni_robot_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(omni_robot_core PUBLIC omni ${OpenCV_LIBS} yaml-cpp hdf5::hdf5 Threads::Threads
                      PRIVATE nlohmann_json::nlohmann_json CURL::libcurl)

add_executable(omni-robot main.cpp)
target_link_libraries(omni-robot PRIVATE omni_robot_core)
