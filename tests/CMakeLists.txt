# Every tests/<area>/<name>_test.cpp is one GoogleTest binary; ctest sees each test case.
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(omni_test_support STATIC support/op_test.cpp)
target_link_libraries(omni_test_support PUBLIC omni GTest::gtest)
target_include_directories(omni_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)

# The tests that count heap allocations replace the allocation functions, as a sanitizer's
# runtime does: a sanitizer build (OMNI_SANITIZE) leaves them out.
set(OMNI_ALLOCATION_COUNTING_TESTS zero_allocation_test dabn_session_test allocation_optimized_test loop_allocation_test)

# The tests that run threads: the control loop and its stages, the drivers end to end, the
# optimized kernels (LSTM/GRU included) at 2-4 threads and their thread pool (parallel_for), the golden policy (DABN adapt included) at 1-4 threads,
# the task interpreter against its fake endpoint (a server thread).
# They carry the label "threaded" (the others "unit"); the target omni_threaded_tests builds
# them alone (the ThreadSanitizer run of scripts/test.sh).
set(OMNI_THREADED_TESTS
  loop_determinism_test drivers_end_to_end_test watchdog_test scheduler_test spsc_queue_test
  conv_winograd_test conv_optimized_test gemm_optimized_test matmul_optimized_test attention_optimized_test
  norm_optimized_test pool_optimized_test elementwise_optimized_test sgemm_optimized_test dabn_test
  session_test golden_parity_test task_interpreter_test recurrent_optimized_test parallel_for_test)
add_custom_target(omni_threaded_tests)

# omni_add_test(SOURCE [extra libraries...])
function(omni_add_test source)
  get_filename_component(name ${source} NAME_WE)
  if(OMNI_SANITIZE AND name IN_LIST OMNI_ALLOCATION_COUNTING_TESTS)
    return()
  endif()
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE omni_test_support GTest::gtest_main ${ARGN})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  set(label unit)
  if(name IN_LIST OMNI_THREADED_TESTS)
    set(label threaded)  # instead of unit: gtest_discover_tests cannot pass a list of labels on
    add_dependencies(omni_threaded_tests ${name})
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${label})
endfunction()

foreach(area graph kernels passes runtime tools)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*_test.cpp)
  foreach(source ${sources})
    omni_add_test(${source})
  endforeach()
endforeach()

# Areas that need the ONNX converter have their own CMakeLists.
if(TARGET omni_onnx)
  foreach(area converters conformance parity)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
      add_subdirectory(${area})
    endif()
  endforeach()
endif()

# The robot app's parts (apps/robot), each test against the real components or faithful fakes.
# Faithful fakes of the robot's devices (tests/robot/fakes) are one library the tests share.
if(TARGET omni_robot_core)
  file(GLOB fake_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/robot/fakes/*.cpp)
  list(FILTER fake_sources EXCLUDE REGEX "_main\\.cpp$")
  # The fakes and the eval test parse JSON with nlohmann-json, a different parser from the drivers' own.
  find_package(nlohmann_json 3 REQUIRED)
  set(robot_test_libraries omni_robot_core nlohmann_json::nlohmann_json)
  if(fake_sources)
    add_library(omni_robot_fakes STATIC ${fake_sources})
    target_include_directories(omni_robot_fakes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/robot)
    target_link_libraries(omni_robot_fakes PUBLIC omni_robot_core PRIVATE nlohmann_json::nlohmann_json)
    list(APPEND robot_test_libraries omni_robot_fakes)
    # Serves the fakes for a hand-run omni-robot (apps/robot/configs/realman_inspire_fake.yaml).
    add_executable(omni-fake-devices robot/fakes/fake_devices_main.cpp)
    target_link_libraries(omni-fake-devices PRIVATE omni_robot_fakes)
    set_target_properties(omni-fake-devices PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  endif()
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/robot/*_test.cpp)
  foreach(source ${sources})
    omni_add_test(${source} ${robot_test_libraries})
    # Tests convert the tiny golden policy with the build's tools (tests/robot/tiny_policy.h).
    get_filename_component(name ${source} NAME_WE)
    if(NOT TARGET ${name})
      continue()  # left out of a sanitizer build
    endif()
    target_compile_definitions(${name} PRIVATE OMNI_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                               OMNI_TOOLS_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
    add_dependencies(${name} omni-convert omni-demo-model)
  endforeach()
endif()

# The loader tests hand-craft files with the generated schema.
target_link_libraries(model_file_test PRIVATE omni_model_schema ZLIB::ZLIB)
add_library(omni_allocation_counter OBJECT support/allocation_counter.cpp)
target_include_directories(omni_allocation_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
foreach(test ${OMNI_ALLOCATION_COUNTING_TESTS})
  if(TARGET ${test})
    target_link_libraries(${test} PRIVATE omni_allocation_counter)
  endif()
endforeach()

# The planner is internal to the runtime; its test reaches into runtime/src.
target_include_directories(memory_planner_test PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src)
target_sources(c_api_test PRIVATE runtime/c_api_compiles.c)

# The command-line tools, driven as a user would.
if(TARGET omni-run)
  add_test(NAME cli.omni_run
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/omni_run_cli_test.sh $<TARGET_FILE:omni-run> $<TARGET_FILE:omni-demo-model>)
  set_tests_properties(cli.omni_run PROPERTIES LABELS cli)
endif()
if(TARGET omni-run)
  add_test(NAME cli.ab_libs
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/ab_libs_cli_test.sh ${PROJECT_SOURCE_DIR}/bench/ab_libs.sh
                   $<TARGET_FILE:omni-run> $<TARGET_FILE:omni-demo-model> $<TARGET_FILE:omni>)
  set_tests_properties(cli.ab_libs PROPERTIES LABELS cli)
endif()
if(TARGET omni-robot AND TARGET omni-convert)
  add_test(NAME cli.omni_robot
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/omni_robot_cli_test.sh $<TARGET_FILE:omni-robot>
                   $<TARGET_FILE:omni-convert> ${PROJECT_SOURCE_DIR}/tests/golden/omniadapt_tiny)
  set_tests_properties(cli.omni_robot PROPERTIES LABELS cli)
  # The paper's experiments pipeline, one row at its smallest (scripts/experiments.py).
  add_test(NAME cli.experiments_smoke
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/experiments_smoke_test.sh
                   ${PROJECT_SOURCE_DIR}/scripts/experiments.py $<TARGET_FILE_DIR:omni-robot>)
  set_tests_properties(cli.experiments_smoke PROPERTIES LABELS cli)
endif()
# One minute of scripts/soak.py: the app against the fake devices, a fault every 8 s, each
# must end in a recovery (the 30-minute run is scripts/soak.sh, by hand).
if(TARGET omni-robot AND TARGET omni-fake-devices)
  add_test(NAME cli.soak_smoke
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/soak.py 1 --bin $<TARGET_FILE_DIR:omni-robot>
                   --output-dir ${CMAKE_BINARY_DIR}/soak_smoke)
  set_tests_properties(cli.soak_smoke PROPERTIES LABELS cli TIMEOUT 600)
endif()

# PyTorch -> ONNX -> omni-convert -> omni-run against PyTorch's outputs (Debian's python3-torch).
if(TARGET omni-convert AND TARGET omni-run)
  add_test(NAME e2e.torch_models
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/e2e/check_torch_models.py
                   ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${CMAKE_BINARY_DIR}/e2e)
  set_tests_properties(e2e.torch_models PROPERTIES LABELS e2e SKIP_RETURN_CODE 77 TIMEOUT 900)
endif()

# The PyTorch reference policy (converters/torch): model, DABN, loss, data, export, goldens.
# Host Python: not part of a cross build's tests.
if(NOT CMAKE_CROSSCOMPILING)
  add_test(NAME torch.reference_policy
           COMMAND /usr/bin/python3 -m unittest discover -s ${CMAKE_CURRENT_SOURCE_DIR}/torch -t ${CMAKE_CURRENT_SOURCE_DIR}/torch)
  set_tests_properties(torch.reference_policy PROPERTIES LABELS python TIMEOUT 900)
endif()

# The Python package omni (runtime/python): Session against the goldens and omni-run, the
# LeRobot-style policy wrapper, omni.replay against omni-robot replay (tests/python).
if(TARGET omni_python AND TARGET omni-run AND TARGET omni-robot AND TARGET omni-convert)
  add_test(NAME python.omni_package
           COMMAND /usr/bin/python3 -m unittest discover -s ${CMAKE_CURRENT_SOURCE_DIR}/python -t ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python.omni_package PROPERTIES LABELS python TIMEOUT 300
                       ENVIRONMENT "OMNI_BIN=${CMAKE_RUNTIME_OUTPUT_DIRECTORY};OMNI_PYTHON=${CMAKE_BINARY_DIR}/python")
endif()

# The fuzz targets' seed corpora and regressions, replayed (tests/fuzz/CMakeLists.txt).
add_subdirectory(fuzz)
