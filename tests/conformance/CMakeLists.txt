# omni-conformance: the ONNX backend node test cases through converter + Session.
if(NOT TARGET omni_onnx)
  return()
endif()

add_executable(omni-conformance omni_conformance.cpp)
target_link_libraries(omni-conformance PRIVATE omni_onnx)

# Every case listed in expected_pass.txt must pass. Regenerate the list from a full run:
#   build/bin/omni-conformance /usr/share/libonnx-testdata/data/node \
#     | awk '$1 == "PASS" {print $2}' | LC_ALL=C sort > tests/conformance/expected_pass.txt
# The runner exits 77 (skipped) when the test data (Debian's libonnx-testdata) is missing.
set(OMNI_ONNX_TEST_DATA /usr/share/libonnx-testdata/data CACHE PATH "ONNX backend test cases (node, pytorch-*)")
add_test(NAME onnx_conformance
         COMMAND omni-conformance ${OMNI_ONNX_TEST_DATA}/node --expect ${CMAKE_CURRENT_SOURCE_DIR}/expected_pass.txt)
set_tests_properties(onnx_conformance PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 LABELS conformance)
# The cases PyTorch's exporter wrote (opset 6 and older forms among them), the same way; their
# lists: expected_pass_<suite>.txt.
foreach(suite pytorch-converted pytorch-operator)
  add_test(NAME onnx_conformance.${suite}
           COMMAND omni-conformance ${OMNI_ONNX_TEST_DATA}/${suite} --expect ${CMAKE_CURRENT_SOURCE_DIR}/expected_pass_${suite}.txt)
  set_tests_properties(onnx_conformance.${suite} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 LABELS conformance)
endforeach()
