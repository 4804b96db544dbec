// ONNX import on hostile bytes: protobuf parse, then the whole conversion (op checks,
// tensor decoding, constant folding, shape inference, validation). External data is refused
// (no model folder), as for any bytes that did not come from a file next to its data.
#include <span>

#include "fuzz_target.h"
#include "omni/onnx_import/convert.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const onnx::ModelProto model = omni::onnx_import::parse_model(std::span(reinterpret_cast<const std::byte*>(data), size));
    omni::onnx_import::convert_model(model);
  } catch (const omni::Error&) {
  }
  return 0;
}
