# Fuzz targets: tests/fuzz/NAME_fuzz.cpp, each defining LLVMFuzzerTestOneInput.
# - A fuzzing build (OMNI_FUZZ=ON with clang; scripts/fuzz.sh makes one in build-fuzz/) links
#   each with libFuzzer: build-fuzz/fuzz/NAME_fuzz.
# - Every other build links each with replay_main.cpp and ctest runs it (fuzz.NAME) over its
#   committed seed corpus (corpus/NAME) and the inputs that once crashed it (regressions/NAME),
#   under the sanitizers too in the sanitizer build.
function(omni_add_fuzz_target name)
  set(source ${CMAKE_CURRENT_SOURCE_DIR}/${name}_fuzz.cpp)
  if(OMNI_FUZZ)
    add_executable(${name}_fuzz ${source})
    target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${name}_fuzz ${source} ${CMAKE_CURRENT_SOURCE_DIR}/replay_main.cpp)
    set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    file(GLOB regressions CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name}/*)
    if(regressions)
      list(APPEND inputs ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    endif()
    add_test(NAME fuzz.${name} COMMAND ${name}_fuzz ${inputs})
    set_tests_properties(fuzz.${name} PROPERTIES LABELS unit)
  endif()
  target_link_libraries(${name}_fuzz PRIVATE ${ARGN})
  set_target_properties(${name}_fuzz PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endfunction()

omni_add_fuzz_target(model_file omni)
omni_add_fuzz_target(npy omni)
if(TARGET omni_onnx)
  omni_add_fuzz_target(onnx_import omni_onnx)
endif()
if(TARGET omni_robot_core)
  omni_add_fuzz_target(config omni_robot_core)
  omni_add_fuzz_target(realman_reply omni_robot_core)
  omni_add_fuzz_target(inspire_frame omni_robot_core)
  omni_add_fuzz_target(linkerhand_can omni_robot_core)
  omni_add_fuzz_target(episode_file omni_robot_core)
  # HDF5 asks malloc for terabytes on a corrupt object header (scripts/fuzz.sh says why that
  # may fail there): under ASan the replay lets it fail too.
  if(TARGET episode_file_fuzz AND NOT OMNI_FUZZ)
    set_tests_properties(fuzz.episode_file PROPERTIES
                         ENVIRONMENT "ASAN_OPTIONS=fast_unwind_on_malloc=0:allocator_may_return_null=1")
  endif()
endif()
