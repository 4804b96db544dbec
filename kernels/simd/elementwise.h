// SIMD elementwise rows (kernels/simd/elementwise.cpp drives them): the binary ops
// Add/Sub/Mul/Div/AddRelu on two rows, a row and a scalar, or a scalar and a row, and the
// unary Relu, Sigmoid and Exp. Each element is computed on its own, with the reference's
// operations in its order (so Add/Sub/Mul/Div/AddRelu/Relu are bitwise the reference's);
// Sigmoid and Exp use simd::exp (vec.h, relative error below 3e-7).
#pragma once

#include <cstdint>

#include "omni/kernels/cpu_features.h"

namespace omni::kernels::simd {

enum class BinaryOp { kAdd, kSub, kMul, kDiv, kAddRelu, kCount };
enum class UnaryOp { kRelu, kSigmoid, kExp, kCount };

// y[i] = a[i] op b[i] (kRows), a[i] op b[0] (kRowScalar) or a[0] op b[i] (kScalarRow), i < n.
enum class Operands { kRows, kRowScalar, kScalarRow, kCount };

using BinaryRowFn = void (*)(const float* a, const float* b, float* y, int64_t n);
using UnaryRowFn = void (*)(const float* x, float* y, int64_t n);

struct ElementwiseOps {
  BinaryRowFn binary[static_cast<int>(BinaryOp::kCount)][static_cast<int>(Operands::kCount)];
  UnaryRowFn unary[static_cast<int>(UnaryOp::kCount)];
};

const ElementwiseOps* elementwise_ops(Isa isa);

}  // namespace omni::kernels::simd

// The templates, for the per-ISA files only (they define OMNI_SIMD_BODY).
#if defined(OMNI_SIMD_BODY)
#include "simd/vec.h"

namespace omni::kernels::simd {
namespace {

template <class V, BinaryOp kOp>
inline typename V::Vec apply(typename V::Vec a, typename V::Vec b) {
  if constexpr (kOp == BinaryOp::kAdd) return V::add(a, b);
  if constexpr (kOp == BinaryOp::kSub) return V::sub(a, b);
  if constexpr (kOp == BinaryOp::kMul) return V::mul(a, b);
  if constexpr (kOp == BinaryOp::kDiv) return V::div(a, b);
  if constexpr (kOp == BinaryOp::kAddRelu) {
    const typename V::Vec s = V::add(a, b);
    return V::select(V::less(s, V::zero()), V::zero(), s);  // std::max(s, 0): NaN stays
  }
}

template <class V, UnaryOp kOp>
inline typename V::Vec apply(typename V::Vec x) {
  if constexpr (kOp == UnaryOp::kRelu) return V::select(V::less(x, V::zero()), V::zero(), x);
  if constexpr (kOp == UnaryOp::kSigmoid) {
    const typename V::Vec one = V::set1(1.0f);
    return V::div(one, V::add(one, exp<V>(V::sub(V::zero(), x))));
  }
  if constexpr (kOp == UnaryOp::kExp) return exp<V>(x);
}

template <class V, BinaryOp kOp, Operands kOperands>
void binary_row(const float* a, const float* b, float* y, int64_t n) {
  using Vec = typename V::Vec;
  constexpr int L = V::kLanes;
  auto in_a = [&](int64_t i, size_t lanes) {
    if constexpr (kOperands == Operands::kScalarRow) return V::set1(a[0]);
    return lanes == static_cast<size_t>(L) ? V::loadu(a + i) : V::load_partial(a + i, lanes);
  };
  auto in_b = [&](int64_t i, size_t lanes) {
    if constexpr (kOperands == Operands::kRowScalar) return V::set1(b[0]);
    return lanes == static_cast<size_t>(L) ? V::loadu(b + i) : V::load_partial(b + i, lanes);
  };
  int64_t i = 0;
  for (; i + L <= n; i += L) V::storeu(y + i, apply<V, kOp>(in_a(i, L), in_b(i, L)));
  if (i < n) {
    const size_t lanes = static_cast<size_t>(n - i);
    const Vec r = apply<V, kOp>(in_a(i, lanes), in_b(i, lanes));
    V::store_partial(y + i, r, lanes);
  }
}

template <class V, UnaryOp kOp>
void unary_row(const float* x, float* y, int64_t n) {
  constexpr int L = V::kLanes;
  int64_t i = 0;
  for (; i + L <= n; i += L) V::storeu(y + i, apply<V, kOp>(V::loadu(x + i)));
  if (i < n)
    V::store_partial(y + i, apply<V, kOp>(V::load_partial(x + i, static_cast<size_t>(n - i))),
                     static_cast<size_t>(n - i));
}

template <class V, BinaryOp kOp>
constexpr auto binary_rows() {
  struct Row {
    BinaryRowFn fns[3];
  };
  return Row{{binary_row<V, kOp, Operands::kRows>, binary_row<V, kOp, Operands::kRowScalar>,
              binary_row<V, kOp, Operands::kScalarRow>}};
}

template <class V>
constexpr ElementwiseOps make_elementwise_ops() {
  ElementwiseOps ops{};
  auto set = [&](BinaryOp op, auto row) {
    for (int k = 0; k < 3; ++k) ops.binary[static_cast<int>(op)][k] = row.fns[k];
  };
  set(BinaryOp::kAdd, binary_rows<V, BinaryOp::kAdd>());
  set(BinaryOp::kSub, binary_rows<V, BinaryOp::kSub>());
  set(BinaryOp::kMul, binary_rows<V, BinaryOp::kMul>());
  set(BinaryOp::kDiv, binary_rows<V, BinaryOp::kDiv>());
  set(BinaryOp::kAddRelu, binary_rows<V, BinaryOp::kAddRelu>());
  ops.unary[static_cast<int>(UnaryOp::kRelu)] = unary_row<V, UnaryOp::kRelu>;
  ops.unary[static_cast<int>(UnaryOp::kSigmoid)] = unary_row<V, UnaryOp::kSigmoid>;
  ops.unary[static_cast<int>(UnaryOp::kExp)] = unary_row<V, UnaryOp::kExp>;
  return ops;
}

}  // namespace
}  // namespace omni::kernels::simd
#endif  // OMNI_SIMD_BODY
