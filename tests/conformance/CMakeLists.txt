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
set(OMNI_ONNX_NODE_TESTS /usr/share/libonnx-testdata/data/node CACHE PATH "ONNX backend node test cases")
add_test(NAME onnx_conformance
         COMMAND omni-conformance ${OMNI_ONNX_NODE_TESTS} --expect ${CMAKE_CURRENT_SOURCE_DIR}/expected_pass.txt)
set_tests_properties(onnx_conformance PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 LABELS conformance)
