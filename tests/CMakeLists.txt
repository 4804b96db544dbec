# Every tests/<area>/<name>_test.cpp is one GoogleTest binary; ctest sees each test case.
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(omni_test_support STATIC support/op_test.cpp)
target_link_libraries(omni_test_support PUBLIC omni GTest::gtest)
target_include_directories(omni_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)

file(GLOB_RECURSE OMNI_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(source ${OMNI_TEST_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE omni_test_support GTest::gtest_main)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endforeach()
