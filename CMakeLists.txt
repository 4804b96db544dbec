cmake_minimum_required(VERSION 3.25)
project(OminiAdapt VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(OMNI_BUILD_TESTS "Build the GoogleTest suites" ON)
option(OMNI_BUILD_APPS "Build the command-line tools" ON)
option(OMNI_BUILD_BENCH "Build the Google Benchmark suites (bench/)" ON)
option(OMNI_BUILD_PYTHON "Build the Python package omni (runtime/python; not in sanitizer or cross builds)" ON)
# A sanitizer build (scripts/test.sh makes one): OMNI_SANITIZE=address,undefined compiles and
# links everything with -fsanitize=...; any report fails the test that triggered it.
set(OMNI_SANITIZE "" CACHE STRING "Sanitizers for every target (e.g. address,undefined); empty: none")
if(OMNI_SANITIZE)
  add_compile_options(-fsanitize=${OMNI_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${OMNI_SANITIZE})
endif()
# A fuzzing build (scripts/fuzz.sh makes one, with OMNI_SANITIZE=address,undefined): clang's
# coverage instrumentation everywhere and the fuzz targets (tests/fuzz) linked with libFuzzer.
option(OMNI_FUZZ "Build the libFuzzer targets (tests/fuzz; needs clang)" OFF)
if(OMNI_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "OMNI_FUZZ needs clang (libFuzzer): configure with CC=clang CXX=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Op schemas and kernels are declared with designated initializers that rely on member
# defaults; GCC 12 would warn about every omitted member.
add_compile_options(-Wall -Wextra -Wno-missing-field-initializers)
# GCC 12 reports `"literal" + std::string` as a -Wrestrict overlap at -O2 (GCC bug 105651,
# fixed in GCC 13): a false positive in libstdc++'s own code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict)
endif()

find_package(Threads REQUIRED)
find_package(FlatBuffers REQUIRED)
find_package(ZLIB REQUIRED)

# The library is built from one object library per layer (graph -> kernels -> runtime);
# op schemas and kernels register themselves from static objects, so every object file
# must reach the final library: a shared library guarantees that.
add_subdirectory(graph)
add_subdirectory(kernels)
add_subdirectory(runtime)

add_library(omni SHARED
  $<TARGET_OBJECTS:omni_graph>
  $<TARGET_OBJECTS:omni_kernels>
  $<TARGET_OBJECTS:omni_runtime>)
target_link_libraries(omni PUBLIC omni_runtime_headers PRIVATE flatbuffers::flatbuffers ZLIB::ZLIB Threads::Threads)
target_link_libraries(omni PUBLIC omni_kernels_headers omni_graph_headers)

# The library (and, with it, the Python package) for `cmake --install`.
install(TARGETS omni LIBRARY DESTINATION lib)
# A sanitizer's runtime would have to be preloaded into the interpreter: no Python package there.
if(OMNI_BUILD_PYTHON AND NOT OMNI_SANITIZE AND NOT CMAKE_CROSSCOMPILING)
  add_subdirectory(runtime/python)
endif()

if(OMNI_BUILD_APPS)
  add_subdirectory(converters)
  add_subdirectory(apps)
endif()

if(OMNI_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
elseif(OMNI_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(OMNI_BUILD_BENCH)
  add_subdirectory(bench)
endif()
