find_package(nlohmann_json 3 REQUIRED)
add_executable(omni-run omni_run.cpp)
target_link_libraries(omni-run PRIVATE omni nlohmann_json::nlohmann_json)
