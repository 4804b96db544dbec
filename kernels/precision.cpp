#include "omni/kernels/precision.h"

namespace omni::kernels {

std::string_view precision_name(Precision precision) { return precision == Precision::kBf16 ? "bf16" : "fp32"; }

std::optional<Precision> parse_precision(std::string_view name) {
  if (name == "fp32") return Precision::kFloat32;
  if (name == "bf16") return Precision::kBf16;
  return std::nullopt;
}

}  // namespace omni::kernels
