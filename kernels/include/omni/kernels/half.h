// Number conversions the reference kernels share:
// - float16 (IEEE 754 binary16) and bfloat16 (the top half of a float32) <-> float32. A
//   kernel stores their elements as Float16 / BFloat16 (two bytes, the raw bits) and
//   computes in float. float -> 16 bits rounds to nearest, ties to even; overflow gives
//   +-inf; Inf and NaN (with its sign, made quiet) are preserved. 16 bits -> float is exact
//   (a signaling NaN comes back quiet). Checked against x86 F16C for every float32 value.
// - float/double -> integer with saturation (Cast, and Pow with an integer base).
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace omni::kernels {

namespace detail {

// v / 2^shift rounded to nearest, ties to even (0 < shift < 32).
constexpr uint32_t shift_right_rounding_to_even(uint32_t v, int shift) {
  const uint32_t quotient = v >> shift;
  const uint32_t remainder = v & ((uint32_t{1} << shift) - 1);
  const uint32_t half = uint32_t{1} << (shift - 1);
  return quotient + ((remainder > half || (remainder == half && (quotient & 1))) ? 1 : 0);
}

}  // namespace detail

struct Float16 {
  uint16_t bits = 0;

  // float32 = sign, 8 exponent bits (bias 127), 23 mantissa bits; float16 = sign, 5 (bias 15), 10.
  static constexpr Float16 from_float(float f) {
    const uint32_t x = std::bit_cast<uint32_t>(f);
    const uint32_t sign = (x >> 16) & 0x8000u;
    const uint32_t exponent = (x >> 23) & 0xffu;
    const uint32_t mantissa = x & 0x7fffffu;
    auto make = [&](uint32_t magnitude) { return Float16{static_cast<uint16_t>(sign | magnitude)}; };
    if (exponent == 0xff) return make(mantissa ? 0x7e00u | (mantissa >> 13) : 0x7c00u);  // NaN (quiet), Inf
    const int e = static_cast<int>(exponent) - 127 + 15;  // float16's biased exponent
    if (e >= 31) return make(0x7c00u);                    // |f| >= 2^16: beyond 65504, rounds to inf
    // Normal: drop 13 mantissa bits; a carry out of the mantissa bumps the exponent (up to inf).
    if (e >= 1) return make(detail::shift_right_rounding_to_even((static_cast<uint32_t>(e) << 23) | mantissa, 13));
    // Subnormal (units of 2^-24): the value is (mantissa | implicit 1) * 2^(exponent - 150).
    if (e < -10) return make(0);  // below 2^-25, half the smallest subnormal (float subnormals too)
    return make(detail::shift_right_rounding_to_even(mantissa | 0x800000u, 14 - e));
  }

  constexpr float to_float() const {
    const uint32_t sign = static_cast<uint32_t>(bits & 0x8000u) << 16;
    const uint32_t exponent = (bits >> 10) & 0x1fu;
    const uint32_t mantissa = bits & 0x3ffu;
    // Inf; NaN with its payload, made quiet (as F16C and ARM's FCVT do).
    if (exponent == 0x1f) return std::bit_cast<float>(sign | 0x7f800000u | (mantissa ? 0x400000u | (mantissa << 13) : 0));
    if (exponent != 0) return std::bit_cast<float>(sign | ((exponent + 127 - 15) << 23) | (mantissa << 13));
    const float magnitude = static_cast<float>(mantissa) * 0x1p-24f;  // subnormal or zero: exact
    return sign ? -magnitude : magnitude;
  }
};

struct BFloat16 {
  uint16_t bits = 0;

  static constexpr BFloat16 from_float(float f) {
    const uint32_t x = std::bit_cast<uint32_t>(f);
    // NaN: keep sign and payload's top bits, force quiet (the payload may lie in the low bits only).
    if ((x & 0x7fffffffu) > 0x7f800000u) return BFloat16{static_cast<uint16_t>((x >> 16) | 0x0040u)};
    // Round the low 16 bits away, ties to even (adding 0x7fff carries iff they exceed half,
    // plus the kept lowest bit for a tie: no branch, so packing loops vectorize); a carry runs
    // into the exponent (the largest finite values give inf).
    return BFloat16{static_cast<uint16_t>((x + 0x7fffu + ((x >> 16) & 1u)) >> 16)};
  }

  constexpr float to_float() const { return std::bit_cast<float>(static_cast<uint32_t>(bits) << 16); }
};

static_assert(sizeof(Float16) == 2 && sizeof(BFloat16) == 2);

template <typename T>
inline constexpr bool kIsHalfFloat = std::is_same_v<T, Float16> || std::is_same_v<T, BFloat16>;

// Truncates toward zero like static_cast, but defined for every input: values beyond the
// target's range (+-inf included) saturate to its min/max, NaN gives 0.
template <typename To, typename From>
To float_to_integer(From x) {
  static_assert(std::is_integral_v<To> && std::is_floating_point_v<From>);
  using Limits = std::numeric_limits<To>;
  if (std::isnan(x)) return 0;
  // min() is 0 or -2^(n-1), exact in From; max() converts exactly or, where From lacks the
  // precision, rounds up to 2^(n-1) or 2^n: everything strictly between converts without UB.
  if (x <= static_cast<From>(Limits::min())) return Limits::min();
  if (x >= static_cast<From>(Limits::max())) return Limits::max();
  return static_cast<To>(x);
}

}  // namespace omni::kernels
