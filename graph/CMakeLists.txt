# graph/: the IR, the op schemas, the model-file format. Depends on nothing of ours.
add_library(omni_graph_headers INTERFACE)
target_include_directories(omni_graph_headers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

set(OMNI_FBS ${CMAKE_CURRENT_SOURCE_DIR}/format/model.fbs)
set(OMNI_FBS_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/model_generated.h)
add_custom_command(
  OUTPUT ${OMNI_FBS_HEADER}
  COMMAND flatbuffers::flatc --cpp --scoped-enums -o ${CMAKE_CURRENT_BINARY_DIR}/generated ${OMNI_FBS}
  DEPENDS ${OMNI_FBS} flatbuffers::flatc
  COMMENT "flatc: generating the model-file schema header"
  VERBATIM)

file(GLOB OMNI_GRAPH_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/ops/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/format/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/passes/*.cpp)
# The generated schema header, for the format code and for tests that hand-craft bad files.
add_custom_target(omni_model_schema_header DEPENDS ${OMNI_FBS_HEADER})
add_library(omni_model_schema INTERFACE)
target_include_directories(omni_model_schema INTERFACE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(omni_model_schema INTERFACE flatbuffers::flatbuffers)
add_dependencies(omni_model_schema omni_model_schema_header)

add_library(omni_graph OBJECT ${OMNI_GRAPH_SOURCES})
target_link_libraries(omni_graph PUBLIC omni_graph_headers PRIVATE omni_model_schema ZLIB::ZLIB)
