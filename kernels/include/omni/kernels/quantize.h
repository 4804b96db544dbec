// Symmetric int8 quantization, the arithmetic of Precision::kInt8 (precision.h), defined once
// here for the reference kernels (the oracle) and the optimized ones.
//
// A float32 x with scale s (> 0) is the integer q = clamp(round(x * (1 / s)), -127, 127):
// round to nearest, ties to even; the clamp is vmaxps / vminps order, so a NaN becomes -127.
// Activations have one scale per tensor, calibrated (omni-convert --calibrate: the largest
// |x| seen, over 127, in the node attribute `input_scale`); weights one per output channel,
// the largest |w| of the channel over 127 (a channel of zeros: scale 1). A GEMM of quantized
// operands sums exact int32 products (|q_x * q_w| <= 127^2, so sums of up to
// kInt8MaxDepth terms cannot overflow) and turns the sum into float32 once, times
// output_scale = alpha * (s_x * s_w).
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

namespace omni::kernels {

inline constexpr float kInt8Max = 127.0f;
// The longest sum an int8 kernel takes: even with the VNNI kernels' +128 offset on the
// activations (products up to 255 * 127), 65536 of them stay below 2^31.
inline constexpr int64_t kInt8MaxDepth = 65536;

// The scale that maps [-max_abs, max_abs] onto [-127, 127] (1 for 0 or a non-finite max_abs).
inline float int8_scale(float max_abs) { return max_abs > 0.0f && std::isfinite(max_abs) ? max_abs / kInt8Max : 1.0f; }

// q of x, given 1 / s (see the top of this file).
inline int32_t quantize_int8(float x, float inv_scale) {
  float v = x * inv_scale;
  v = v > -kInt8Max ? v : -kInt8Max;
  v = v < kInt8Max ? v : kInt8Max;
  return static_cast<int32_t>(std::nearbyint(v));
}

// A K x N weight matrix quantized per column (an output channel of a Gemm's B).
struct Int8Columns {
  int64_t k = 0, n = 0;
  std::vector<int8_t> values;  // [k][n], row-major
  std::vector<float> scales;   // [n]: s_w of each column
  std::vector<int32_t> sums;   // [n]: the sum of each column's values
  int8_t at(int64_t row, int64_t col) const { return values[static_cast<size_t>(row * n + col)]; }
  // -128 x each column's sum: what takes back the VNNI kernels' +128 on the activations.
  std::vector<int32_t> unsigned_offsets() const {
    std::vector<int32_t> out;
    for (int32_t sum : sums) out.push_back(-128 * sum);
    return out;
  }
};

// The K x N matrix w[k * k_stride + n * n_stride], each column with its own scale.
Int8Columns quantize_int8_columns(const float* w, int64_t k_stride, int64_t n_stride, int64_t k, int64_t n);

class PrepareContext;
// Whether a Gemm node computes in int8 at its precision: Precision::kInt8, a positive finite
// `input_scale`, float32 A at run time, constant float32 B, K <= kInt8MaxDepth. The
// reference Gemm and the int8 kernels then compute the same sums.
bool int8_gemm(const PrepareContext& ctx);
// And a Conv or FusedConv: Precision::kInt8, a positive finite `input_scale`, float32 X of
// rank 3 or 4, constant float32 W, group 1, K = C x kernel <= kInt8MaxDepth.
bool int8_conv(const PrepareContext& ctx);

// alpha * (input_scale * scales[n]) for each column: what one column's int32 sums are multiplied by.
std::vector<float> int8_output_scales(float input_scale, const std::vector<float>& weight_scales, float alpha = 1.0f);

}  // namespace omni::kernels
