// SIMD row functions of the normalizations (kernels/simd/norm.cpp drives them, one row per
// task): LayerNormalization over the last axes, Softmax along the last axis, and the
// per-channel affine of BatchNormalization. Sums are in float, in simd::sum's fixed order;
// the reference sums in double (each test documents the resulting tolerance).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include "omni/kernels/cpu_features.h"

namespace omni::kernels::simd {

struct LayerNormRow {
  const float* scale = nullptr;  // [n], or one value when scale_broadcast
  const float* bias = nullptr;   // [n], one value when bias_broadcast, or null
  bool scale_broadcast = false, bias_broadcast = false;
  float epsilon = 1e-5f;
};

struct NormOps {
  // y = (x - mean) * inv_std * scale + bias over one row of n; returns mean and inv_std.
  void (*layer_norm_row)(const LayerNormRow& p, const float* x, float* y, int64_t n, float* mean, float* inv_std);
  // y = exp(x - max) / sum over one row of n.
  void (*softmax_row)(const float* x, float* y, int64_t n);
  // y = (x - shift) * gain + bias over n values (BatchNormalization's order of operations).
  void (*affine_row)(const float* x, float* y, int64_t n, float shift, float gain, float bias);
};

const NormOps* norm_ops(Isa isa);

}  // namespace omni::kernels::simd

// The templates, for the per-ISA files only (they define OMNI_SIMD_BODY).
#if defined(OMNI_SIMD_BODY)
#include "simd/vec.h"

namespace omni::kernels::simd {
namespace {

// Calls f(offset, vector, lanes) over [0, n): whole vectors, then one partial vector (lanes
// < kLanes) that f must store partially.
template <class V, class F>
inline void for_each_vector(const float* x, int64_t n, F&& f) {
  constexpr int L = V::kLanes;
  int64_t i = 0;
  for (; i + L <= n; i += L) f(i, V::loadu(x + i), static_cast<size_t>(L));
  if (i < n) f(i, V::load_partial(x + i, static_cast<size_t>(n - i)), static_cast<size_t>(n - i));
}

template <class V>
inline void store(float* p, typename V::Vec v, size_t lanes) {
  lanes == static_cast<size_t>(V::kLanes) ? V::storeu(p, v) : V::store_partial(p, v, lanes);
}

template <class V>
void layer_norm_row(const LayerNormRow& p, const float* x, float* y, int64_t n, float* mean_out, float* inv_std_out) {
  using Vec = typename V::Vec;
  const float mean = sum<V>(x, n) / static_cast<float>(n);
  const Vec mean_v = V::set1(mean);
  const float squares = sum<V>(x, n, [&](Vec v) {
    const Vec d = V::sub(v, mean_v);
    return V::mul(d, d);
  });
  const float inv_std = 1.0f / std::sqrt(squares / static_cast<float>(n) + p.epsilon);
  const Vec inv_std_v = V::set1(inv_std);
  const Vec scale_v = V::set1(p.scale[0]);
  const Vec bias_v = p.bias ? V::set1(p.bias[0]) : V::zero();
  // The reference's order: ((x - mean) * inv_std) * scale, then + bias.
  for_each_vector<V>(x, n, [&](int64_t i, Vec v, size_t lanes) {
    auto load = [&](const float* q) {
      return lanes == static_cast<size_t>(V::kLanes) ? V::loadu(q) : V::load_partial(q, lanes);
    };
    Vec t = V::mul(V::mul(V::sub(v, mean_v), inv_std_v), p.scale_broadcast ? scale_v : load(p.scale + i));
    if (p.bias) t = V::add(t, p.bias_broadcast ? bias_v : load(p.bias + i));
    store<V>(y + i, t, lanes);
  });
  *mean_out = mean;
  *inv_std_out = inv_std;
}

template <class V>
void softmax_row(const float* x, float* y, int64_t n) {
  using Vec = typename V::Vec;
  constexpr float kMinusInf = -std::numeric_limits<float>::infinity();
  Vec max_v = V::set1(kMinusInf);
  for_each_vector<V>(x, n, [&](int64_t, Vec v, size_t lanes) {
    max_v = V::max(max_v, V::select(V::first_lanes(lanes), v, V::set1(kMinusInf)));
  });
  const Vec shift = V::set1(V::reduce_max(max_v));
  for_each_vector<V>(x, n, [&](int64_t i, Vec v, size_t lanes) { store<V>(y + i, exp<V>(V::sub(v, shift)), lanes); });
  const Vec inv_sum = V::set1(1.0f / sum<V>(y, n));
  for_each_vector<V>(y, n, [&](int64_t i, Vec v, size_t lanes) { store<V>(y + i, V::mul(v, inv_sum), lanes); });
}

template <class V>
void affine_row(const float* x, float* y, int64_t n, float shift, float gain, float bias) {
  using Vec = typename V::Vec;
  const Vec shift_v = V::set1(shift), gain_v = V::set1(gain), bias_v = V::set1(bias);
  for_each_vector<V>(x, n, [&](int64_t i, Vec v, size_t lanes) {
    store<V>(y + i, V::add(V::mul(V::sub(v, shift_v), gain_v), bias_v), lanes);
  });
}

template <class V>
constexpr NormOps make_norm_ops() {
  return {layer_norm_row<V>, softmax_row<V>, affine_row<V>};
}

}  // namespace
}  // namespace omni::kernels::simd
#endif  // OMNI_SIMD_BODY
