// The .npy reader on hostile bytes: a strict header parse, shape and length checks.
#include "fuzz_target.h"
#include "omni/error.h"
#include "omni/npy.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    omni::parse_npy(data, size);
  } catch (const omni::Error&) {
  }
  return 0;
}
