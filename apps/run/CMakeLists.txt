add_executable(omni-run omni_run.cpp)
target_link_libraries(omni-run PRIVATE omni)
