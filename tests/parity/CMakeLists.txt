# OmniAdapt policy parity: the converter library + the runtime against PyTorch's outputs.
#   omniadapt_convert_test  the converter's DABN mapping and metadata
#   golden_parity_test      the committed tiny goldens (tests/golden/omniadapt_tiny), no PyTorch
#   parity.full_size_*      exports the full-size policy with PyTorch and runs omni-parity on it
#                           (skipped, exit 77, without python3-torch)
#   cli.omni_run_task       omni-run --task / --dabn
add_library(omni_parity STATIC policy_parity.cpp)
target_link_libraries(omni_parity PUBLIC omni_onnx)

omni_add_test(${CMAKE_CURRENT_SOURCE_DIR}/omniadapt_convert_test.cpp omni_onnx)
target_include_directories(omniadapt_convert_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/converters)

omni_add_test(${CMAKE_CURRENT_SOURCE_DIR}/golden_parity_test.cpp omni_parity)
target_compile_definitions(golden_parity_test PRIVATE OMNI_GOLDEN_DIR="${PROJECT_SOURCE_DIR}/tests/golden/omniadapt_tiny")

add_executable(omni-parity omni_parity_main.cpp)
target_link_libraries(omni-parity PRIVATE omni_parity)
set_target_properties(omni-parity PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)

# The full-size policy (3 views, ResNet18, d_model 512, T = 50), both variants, at 240x320
# (about 4 minutes on 2 cores with the exports, 1 minute when they are reused) and at 480x640
# (about 12 minutes with the exports: labelled slow).
foreach(size 240x320 480x640)
  add_test(NAME parity.full_size_${size}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/full_size_parity.py
                   $<TARGET_FILE:omni-parity> ${CMAKE_BINARY_DIR}/parity --sizes ${size})
endforeach()
# One at a time: each export uses both cores.
set_tests_properties(parity.full_size_240x320 PROPERTIES LABELS "parity;e2e" SKIP_RETURN_CODE 77 TIMEOUT 900
                                                         RESOURCE_LOCK omni_full_size_parity)
set_tests_properties(parity.full_size_480x640 PROPERTIES LABELS "parity;e2e;slow" SKIP_RETURN_CODE 77 TIMEOUT 2400
                                                         RESOURCE_LOCK omni_full_size_parity)

# omni-run --task / --dabn on the converted golden policy.
if(TARGET omni-run AND TARGET omni-convert)
  add_test(NAME cli.omni_run_task
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/omni_run_task_test.sh $<TARGET_FILE:omni-convert>
                   $<TARGET_FILE:omni-run> ${PROJECT_SOURCE_DIR}/tests/golden/omniadapt_tiny)
  set_tests_properties(cli.omni_run_task PROPERTIES LABELS cli)
endif()
