// The arithmetic a session's GEMM-based kernels (Gemm, MatMul, and the convolutions that run as
// one GEMM: im2col and 1x1) use.
//
//   kFloat32  float32 operands and sums.
//   kBf16     operands rounded to bfloat16 (nearest, ties to even) as they are packed, their
//             products (exact in float32) summed in float32, the epilogue (bias, scale,
//             residual, ReLU) in float32: vdpbf16ps on AVX512-BF16, twice the multiply-adds of
//             an FMA per instruction; on other x86 CPUs the same products through float32 FMAs
//             (correct, not faster). Where no bf16 kernel exists (aarch64, the reference
//             kernels) the node runs in float32.
//   kInt8     (Gemm and the im2col/1x1 convolutions with constant weights) symmetric int8
//             operands (quantize.h): the activations with the node's calibrated
//             `input_scale`, the weights per output channel, exact int32 sums, the epilogue
//             in float32: vpdpbusd on AVX512-VNNI, four times the multiply-adds of an FMA per
//             instruction. A node without that kernel here (no VNNI, aarch64, no
//             `input_scale`) runs in float32; the reference Gemm and Conv compute the int8
//             form too (the oracle).
// Other ops (MatMul in int8, Winograd convolutions, convolutions of fewer than 64 filters,
// attention, norms) compute in float32 either way.
#pragma once

#include <cstddef>
#include <optional>
#include <string_view>

namespace omni::kernels {

enum class Precision { kFloat32, kBf16, kInt8 };

std::string_view precision_name(Precision precision);  // "fp32", "bf16", "int8"
std::optional<Precision> parse_precision(std::string_view name);

// Whether the bf16 kernels of `op` round input `input` to bfloat16 as they pack it: Gemm's and
// MatMul's A and B, a convolution's X and W (not a bias or a residual, added in float32). A
// constant there may be stored rounded (omni-convert stores such weights as bfloat16) without
// changing what the kernel computes.
bool bf16_kernels_round_input(std::string_view op, size_t input);

}  // namespace omni::kernels
