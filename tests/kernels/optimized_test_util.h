// Checks an optimized kernel against its reference kernel, through the real session, on every
// ISA this CPU runs (the cap of cpu_features.h forces each path):
//   - the expected optimized kernel is the one chosen (so the test exercises it);
//   - its outputs are within the tolerance of the reference's;
//   - 1, 2, 3 and 4 threads give bitwise identical outputs (OpTest::run itself checks that
//     two runs of one session agree bitwise, after poisoning the outputs).
//
// Tolerance. Every optimized kernel here is a sum of K products (a GEMM), accumulated in the
// reference's k order but with fused multiply-adds and, where noted, an epilogue of bias /
// residual adds. Each of the two results is within K * u * S of the exact value (u = 2^-24,
// S = the same sum over |terms|, Higham's bound), so we allow
//   |optimized - reference| <= (2 K + 8) * u * S  (+ 1e-30 for exact zeros)
// elementwise, where S is the reference kernel run on the absolute values of every input and
// float attribute, without the activation (ReLU only shrinks differences). At
// Precision::kBf16 the optimized kernel multiplies operands rounded to bfloat16 (8 significant
// bits: relative error <= 2^-8 each), so each product is off by at most (2^-7 + 2^-16) of its
// magnitude: (2^-7 + 2^-15) * S more is allowed.
//
// At Precision::kInt8 the sums are exact int32 and the epilogue takes the reference's order of
// roundings, so an int8 kernel must equal the int8 reference kernel bitwise
// (expect_int8_matches_reference).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "omni/graph/graph.h"
#include "omni/kernels/cpu_features.h"
#include "omni/kernels/quantize.h"
#include "omni/omni.h"
#include "op_test.h"

namespace omni::testing {

using kernels::Isa;

// Sets the ISA cap for one scope.
class ScopedIsaCap {
 public:
  explicit ScopedIsaCap(Isa isa) : saved_(kernels::isa_cap()) { kernels::set_isa_cap(isa); }
  ~ScopedIsaCap() { kernels::set_isa_cap(saved_); }
  ScopedIsaCap(const ScopedIsaCap&) = delete;
  ScopedIsaCap& operator=(const ScopedIsaCap&) = delete;

 private:
  Isa saved_;
};

// The SIMD ISAs of this CPU (every one has optimized kernels).
inline std::vector<Isa> optimized_isas() {
  std::vector<Isa> out;
  for (Isa isa : kernels::available_isas()) {
    if (isa != Isa::kReference) out.push_back(isa);
  }
  return out;
}

// One node with its inputs: buildable as given, or on absolute values for the tolerance.
struct NodeCase {
  struct Input {
    std::optional<Tensor> tensor;  // nullopt: omitted optional input
    bool constant = false;
  };
  std::string op;
  std::vector<Input> inputs;
  graph::Attributes attrs;

  NodeCase& input(Tensor t) { return inputs.push_back({std::move(t), false}), *this; }
  NodeCase& constant(Tensor t) { return inputs.push_back({std::move(t), true}), *this; }
  NodeCase& no_input() { return inputs.push_back({std::nullopt, false}), *this; }
  NodeCase& attr(const std::string& name, graph::AttrValue v) { return attrs[name] = std::move(v), *this; }

  OpTest make(bool absolute = false) const {
    OpTest t(op);
    for (const Input& in : inputs) {
      if (!in.tensor) {
        t.no_input();
        continue;
      }
      Tensor tensor = *in.tensor;
      if (absolute && tensor.dtype == DType::kFloat32) {
        std::vector<float> v = tensor.values<float>();
        for (float& x : v) x = std::fabs(x);
        tensor = Tensor::f32(tensor.shape, v);
      }
      in.constant ? t.constant(std::move(tensor)) : t.input(std::move(tensor));
    }
    for (const auto& [name, value] : attrs) {
      if (absolute && name == "activation") continue;
      if (absolute && std::holds_alternative<float>(value)) {
        t.attr(name, std::fabs(std::get<float>(value)));
      } else {
        t.attr(name, value);
      }
    }
    return t;
  }
};

// The thread counts every optimized kernel is checked at against 1 thread: 2 to this.
inline constexpr int kMaxTestThreads = 4;

inline SessionOptions fastest(int threads, kernels::Precision precision = kernels::Precision::kFloat32) {
  SessionOptions o;
  o.threads = threads;
  o.kernels = KernelChoice::kFastest;
  o.precision = precision;
  o.float32_heads = false;  // the node under test is its graph's output head
  return o;
}

// The kernel the session picks for the node under the current ISA cap.
inline std::string chosen_kernel(const NodeCase& c, kernels::Precision precision = kernels::Precision::kFloat32) {
  Session s = Session::from_graph(c.make().build(), fastest(1, precision));
  return s.steps().at(0).kernel;
}

// Runs the case on every optimized ISA and checks kernel choice, tolerance and thread
// determinism. `k` is the length of the sums; `variant` a part of the expected kernel name
// (e.g. "im2col"), or empty to accept any optimized kernel.
inline void expect_matches_reference(const NodeCase& c, int64_t k, const std::string& variant,
                                     kernels::Precision precision = kernels::Precision::kFloat32) {
  const std::vector<float> expected = c.make().run()[0].values<float>();
  const std::vector<float> magnitude = c.make(true).run()[0].values<float>();
  const double u = std::ldexp(1.0, -24);
  const double factor = (2.0 * static_cast<double>(k) + 8.0) * u +
                        (precision == kernels::Precision::kBf16 ? std::ldexp(1.0, -7) + std::ldexp(1.0, -15) : 0.0);
  for (Isa isa : optimized_isas()) {
    ScopedIsaCap cap(isa);
    SCOPED_TRACE(std::string("isa ") + std::string(kernels::isa_name(isa)));
    const std::string kernel = chosen_kernel(c, precision);
    EXPECT_NE(kernel.find(std::string(kernels::isa_name(isa))), std::string::npos) << "chose " << kernel;
    EXPECT_NE(kernel.find(variant), std::string::npos) << "chose " << kernel << ", expected a " << variant << " kernel";
    const Tensor one = c.make().run(1, fastest(1, precision))[0];
    for (int threads = 2; threads <= kMaxTestThreads; ++threads) {
      EXPECT_EQ(one.bytes, c.make().run(1, fastest(threads, precision))[0].bytes)
          << "1 and " << threads << " threads differ";
    }
    const std::vector<float> actual = one.values<float>();
    ASSERT_EQ(actual.size(), expected.size());
    size_t bad = 0;
    for (size_t i = 0; i < actual.size(); ++i) {
      const double tol = factor * magnitude[i] + 1e-30;
      if (!(std::fabs(static_cast<double>(actual[i]) - expected[i]) <= tol)) {
        if (++bad <= 3) {
          ADD_FAILURE() << "at " << i << ": " << actual[i] << " vs reference " << expected[i] << " (tolerance " << tol
                        << ")";
        }
      }
    }
    EXPECT_EQ(bad, 0u) << "elements outside the tolerance";
  }
}

// The reference kernels at Precision::kInt8 (the int8 oracle).
inline SessionOptions int8_reference() {
  SessionOptions o = OpTest::reference_options();
  o.precision = kernels::Precision::kInt8;
  o.float32_heads = false;  // the node under test is its graph's output head
  return o;
}

// The case with input 0's int8 input_scale from its largest |value| times `headroom` (< 1:
// the largest values clamp).
inline NodeCase with_input_scale(NodeCase c, float headroom = 1.0f) {
  float max_abs = 0.0f;
  for (float v : c.inputs[0].tensor->values<float>()) max_abs = std::max(max_abs, std::fabs(v));
  return c.attr("input_scale", kernels::int8_scale(max_abs * headroom));
}

// Runs the case (with an input_scale) at Precision::kInt8 on every optimized ISA: where the CPU
// has AVX512-VNNI the int8 kernel (a `variant` one) is chosen and equals the int8 reference's
// bits at 1 to kMaxTestThreads threads; elsewhere no int8 kernel is chosen.
inline void expect_int8_matches_reference(const NodeCase& c, const std::string& variant) {
  const Tensor expected = c.make().run(1, int8_reference())[0];
  for (Isa isa : optimized_isas()) {
    ScopedIsaCap cap(isa);
    SCOPED_TRACE(std::string("isa ") + std::string(kernels::isa_name(isa)));
    const bool vnni = isa == Isa::kAvx512 && kernels::cpu_features().avx512_vnni;
    const std::string kernel = chosen_kernel(c, kernels::Precision::kInt8);
    EXPECT_EQ(kernel.find("qs8") != std::string::npos, vnni) << "chose " << kernel;
    if (!vnni) continue;  // a float32 kernel: its own tests
    EXPECT_NE(kernel.find(variant), std::string::npos) << "chose " << kernel << ", expected a " << variant << " kernel";
    for (int threads = 1; threads <= kMaxTestThreads; ++threads) {
      EXPECT_EQ(c.make().run(1, fastest(threads, kernels::Precision::kInt8))[0].bytes, expected.bytes)
          << threads << " threads: not the int8 reference's bits";
    }
  }
}

}  // namespace omni::testing
