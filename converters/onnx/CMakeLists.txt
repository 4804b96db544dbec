# converters/onnx/: ONNX ModelProto -> graph::Graph (library omni_onnx) and the omni-convert tool.
find_package(Protobuf REQUIRED)
find_package(ONNX REQUIRED)
# The tests and the conformance runner (other directories) use the ONNX protobuf classes too;
# imported targets are directory-scoped unless made global. The whole ONNX export set goes
# global, so that a later find_package(ONNX) elsewhere finds it complete and returns early.
foreach(target protobuf::libprotobuf onnx onnx_proto onnxifi onnxifi_dummy onnxifi_loader onnxifi_wrapper)
  get_target_property(is_global ${target} IMPORTED_GLOBAL)
  if(NOT is_global)
    set_target_properties(${target} PROPERTIES IMPORTED_GLOBAL TRUE)
  endif()
endforeach()

file(GLOB OMNI_ONNX_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(omni_onnx STATIC ${OMNI_ONNX_SOURCES})
target_include_directories(omni_onnx PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# onnx_proto: the ModelProto classes (in our public header); onnx: ONNX's operator schemas,
# used only to resolve which version of an op a model's opset import means.
target_link_libraries(omni_onnx PUBLIC omni onnx_proto PRIVATE onnx)

add_executable(omni-convert omni_convert_main.cpp)
target_link_libraries(omni-convert PRIVATE omni_onnx)
