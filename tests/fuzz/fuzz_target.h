// The one entry point every fuzz target defines (libFuzzer's): run the code under test on
// `data`. Hostile input may be rejected with an exception of the component's error type;
// anything else (a crash, a sanitizer report, another exception, a hang) is a finding.
// Built two ways (tests/fuzz/CMakeLists.txt): with libFuzzer (OMNI_FUZZ, clang), and with
// replay_main.cpp, which runs the committed corpus and regressions as a ctest.
#pragma once

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
