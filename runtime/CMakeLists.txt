# runtime/: the public API (Session, C API, .npy I/O), loader, planner and arena.
add_library(omni_runtime_headers INTERFACE)
target_include_directories(omni_runtime_headers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(omni_runtime_headers INTERFACE omni_graph_headers)

file(GLOB OMNI_RUNTIME_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(omni_runtime OBJECT ${OMNI_RUNTIME_SOURCES})
target_include_directories(omni_runtime PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(omni_runtime PUBLIC omni_runtime_headers omni_kernels_headers)
