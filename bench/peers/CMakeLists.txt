# OpenCV DNN peer of the whole-model comparison (compare.sh); skipped where OpenCV's dnn module
# is missing (e.g. the aarch64 cross build).
find_package(OpenCV QUIET COMPONENTS core dnn)
if(NOT OpenCV_FOUND)
  message(STATUS "bench/peers: OpenCV dnn not found, opencv_dnn_bench not built")
  return()
endif()
add_executable(opencv_dnn_bench opencv_dnn_bench.cpp)
target_link_libraries(opencv_dnn_bench PRIVATE omni ${OpenCV_LIBS})
target_include_directories(opencv_dnn_bench SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
set_target_properties(opencv_dnn_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
