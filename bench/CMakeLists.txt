# Whole-model peer comparison (bench/peers/compare.sh): its OpenCV DNN peer needs no Google
# Benchmark, so it comes first.
add_subdirectory(peers)

# Google Benchmark suites (Debian's libbenchmark-dev). Where it is missing (e.g. the aarch64
# cross build without the arm64 package) the benchmarks are skipped, not the build.
find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(STATUS "bench/: Google Benchmark not found, benchmarks not built")
  return()
endif()

set(OMNI_BENCH_SOURCES kernels_bench.cpp fma_peak.cpp conv_winograd_bench.cpp nn_kernels_bench.cpp eigen_sgemm_peer.cpp)
# The SGEMM peer: Eigen (the design card's linear-algebra package), vectorized for the build
# machine as a user would build it (its benchmarks register only where that ISA runs).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# OpenMP: Eigen's own threads, and the FMA peak's (the library has its own pool).
find_package(OpenMP REQUIRED COMPONENTS CXX)
# GCC 12 warns about its own avx512fintrin.h there (_mm512_undefined_*, GCC bug 105593, fixed
# in 13): -Wno-maybe-uninitialized for this file only.
if(NOT CMAKE_CROSSCOMPILING)
  set_source_files_properties(eigen_sgemm_peer.cpp PROPERTIES COMPILE_OPTIONS "-march=native;-Wno-maybe-uninitialized")
endif()
# The FMA peak loops, like the micro-kernels, get their ISA's flags only.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  list(APPEND OMNI_BENCH_SOURCES fma_peak_avx2.cpp fma_peak_avx512.cpp)
  set_source_files_properties(fma_peak_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
  set_source_files_properties(fma_peak_avx512.cpp PROPERTIES
                              COMPILE_OPTIONS "-mavx512f;-mavx512bw;-mavx512dq;-mavx512vl;-mfma")
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64)$")
  list(APPEND OMNI_BENCH_SOURCES fma_peak_neon.cpp)
endif()

add_executable(omni_kernels_bench ${OMNI_BENCH_SOURCES})
target_link_libraries(omni_kernels_bench PRIVATE omni benchmark::benchmark OpenMP::OpenMP_CXX Eigen3::Eigen)
set_target_properties(omni_kernels_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)

# Smoke mode for CI: every family runs briefly at one small shape; no timing is checked.
if(OMNI_BUILD_TESTS)
  add_test(NAME bench.kernels_smoke
           COMMAND omni_kernels_bench --benchmark_min_time=0.01
                   "--benchmark_filter=FmaPeak|Sgemm/.*/square_256/|Conv/layer4_3x3_512/|ConvWinograd/resnet18_14x14x256/|NN/MaxPool/resnet18|NN/Attention/policy_cross")
  set_tests_properties(bench.kernels_smoke PROPERTIES LABELS bench TIMEOUT 300)
endif()
