# kernels/: one file per op family; reference kernels are the oracle, optimized variants
# register beside them. Uses graph/ op definitions only.
add_library(omni_kernels_headers INTERFACE)
target_include_directories(omni_kernels_headers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(omni_kernels_headers INTERFACE omni_graph_headers)

file(GLOB OMNI_KERNEL_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/reference/*.cpp)
add_library(omni_kernels OBJECT ${OMNI_KERNEL_SOURCES})
target_link_libraries(omni_kernels PUBLIC omni_kernels_headers PRIVATE OpenMP::OpenMP_CXX)
