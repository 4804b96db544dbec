# kernels/: one file per op family; reference kernels are the oracle, optimized variants
# register beside them. Uses graph/ op definitions only.
#   reference/  plain loops, the oracle
#   gemm/       portable SGEMM driver (packing, blocking, tiles) and the kernels built on it
#   x86/, arm/  per-ISA micro-kernels, each file compiled with its ISA's flags only
add_library(omni_kernels_headers INTERFACE)
# include/ is the public API; the kernels folder itself lets tests and benchmarks reach the
# GEMM driver ("gemm/sgemm.h").
target_include_directories(omni_kernels_headers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(omni_kernels_headers INTERFACE omni_graph_headers)

file(GLOB OMNI_KERNEL_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/reference/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/gemm/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/simd/*.cpp)

# Micro-kernels: the ISA is chosen at run time (cpu_features.h), so only these files get the
# ISA flags and the rest of the library runs on any CPU of the architecture.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  file(GLOB OMNI_AVX2_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/x86/*_avx2.cpp)
  file(GLOB OMNI_AVX512_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/x86/*_avx512.cpp)
  set_source_files_properties(${OMNI_AVX2_SOURCES} PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
  file(GLOB OMNI_AVX512BF16_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/x86/*_avx512bf16.cpp)
  set_source_files_properties(${OMNI_AVX512_SOURCES} PROPERTIES
                              COMPILE_OPTIONS "-mavx512f;-mavx512bw;-mavx512dq;-mavx512vl;-mfma")
  set_source_files_properties(${OMNI_AVX512BF16_SOURCES} PROPERTIES
                              COMPILE_OPTIONS "-mavx512f;-mavx512bw;-mavx512dq;-mavx512vl;-mfma;-mavx512bf16")
  file(GLOB OMNI_AVX512VNNI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/x86/*_avx512vnni.cpp)
  set_source_files_properties(${OMNI_AVX512VNNI_SOURCES} PROPERTIES
                              COMPILE_OPTIONS "-mavx512f;-mavx512bw;-mavx512dq;-mavx512vl;-mfma;-mavx512vnni")
  list(APPEND OMNI_KERNEL_SOURCES ${OMNI_AVX2_SOURCES} ${OMNI_AVX512_SOURCES} ${OMNI_AVX512BF16_SOURCES}
       ${OMNI_AVX512VNNI_SOURCES})
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64)$")
  file(GLOB OMNI_NEON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/arm/*_neon.cpp)
  list(APPEND OMNI_KERNEL_SOURCES ${OMNI_NEON_SOURCES})  # NEON is baseline aarch64
endif()

add_library(omni_kernels OBJECT ${OMNI_KERNEL_SOURCES})
target_link_libraries(omni_kernels PUBLIC omni_kernels_headers PRIVATE Threads::Threads)
