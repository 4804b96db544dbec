# ONNX converter tests: each *_test.cpp is one GoogleTest binary linked with omni_onnx.
if(NOT TARGET omni_onnx)
  return()
endif()

file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(source ${sources})
  omni_add_test(${source} omni_onnx)
endforeach()

# The CLI test runs the real omni-convert binary.
if(TARGET onnx_cli_test)
  add_dependencies(onnx_cli_test omni-convert)
  target_compile_definitions(onnx_cli_test PRIVATE OMNI_CONVERT_PATH="$<TARGET_FILE:omni-convert>")
endif()
