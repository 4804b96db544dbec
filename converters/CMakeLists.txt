# converters/: ONNX -> IR (C++), demo model builder, PyTorch reference (Python).
add_subdirectory(demo)
option(OMNI_BUILD_ONNX_CONVERTER "Build omni-convert (needs libonnx-dev, libprotobuf-dev)" ON)
if(OMNI_BUILD_ONNX_CONVERTER AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/onnx/CMakeLists.txt)
  add_subdirectory(onnx)
endif()
