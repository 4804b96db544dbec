add_executable(omni-demo-model omni_demo_model.cpp)
target_link_libraries(omni-demo-model PRIVATE omni)
