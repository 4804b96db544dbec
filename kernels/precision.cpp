#include "omni/kernels/precision.h"

namespace omni::kernels {

std::string_view precision_name(Precision precision) {
  switch (precision) {
    case Precision::kBf16:
      return "bf16";
    case Precision::kInt8:
      return "int8";
    default:
      return "fp32";
  }
}

std::optional<Precision> parse_precision(std::string_view name) {
  if (name == "fp32") return Precision::kFloat32;
  if (name == "bf16") return Precision::kBf16;
  if (name == "int8") return Precision::kInt8;
  return std::nullopt;
}

bool bf16_kernels_round_input(std::string_view op, size_t input) {
  return input <= 1 && (op == "Gemm" || op == "MatMul" || op == "Conv" || op == "FusedConv");
}

}  // namespace omni::kernels
