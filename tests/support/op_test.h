// Runs one op through the real pipeline (graph -> validation -> shape inference -> kernel
// choice -> memory plan -> run) so op tests exercise exactly what a model does.
//
//   OpTest t("Add");
//   t.input(Tensor::f32({2, 3}, {...})).input(Tensor::f32({3}, {...}));
//   std::vector<Tensor> out = t.run();   // reference kernels
//   EXPECT_EQ(out[0].shape, (Shape{2, 3}));
#pragma once

#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "omni/graph/graph.h"
#include "omni/omni.h"

namespace omni::testing {

using graph::Shape;

// A tensor owned by a test.
struct Tensor {
  DType dtype = DType::kFloat32;
  Shape shape;
  std::vector<uint8_t> bytes;

  template <typename T>
  static Tensor of(Shape shape, const std::vector<T>& values) {
    Tensor t{dtype_of<T>(), std::move(shape), std::vector<uint8_t>(values.size() * sizeof(T))};
    if (!values.empty()) std::memcpy(t.bytes.data(), values.data(), t.bytes.size());
    return t;
  }
  static Tensor f32(Shape shape, const std::vector<float>& v) { return of<float>(std::move(shape), v); }
  static Tensor i64(Shape shape, const std::vector<int64_t>& v) { return of<int64_t>(std::move(shape), v); }
  static Tensor i32(Shape shape, const std::vector<int32_t>& v) { return of<int32_t>(std::move(shape), v); }
  static Tensor boolean(Shape shape, const std::vector<bool>& v);
  static Tensor u8(Shape shape, const std::vector<uint8_t>& v) { return of<uint8_t>(std::move(shape), v); }

  template <typename T>
  std::vector<T> values() const {
    std::vector<T> v(bytes.size() / sizeof(T));
    if (!v.empty()) std::memcpy(v.data(), bytes.data(), bytes.size());
    return v;
  }
};

class OpTest {
 public:
  explicit OpTest(std::string op) : op_(std::move(op)) {}

  // A graph input, fed at run time.
  OpTest& input(Tensor t);
  // A constant input (an initializer), e.g. Reshape's shape or Conv's weights.
  OpTest& constant(Tensor t);
  // An omitted optional input.
  OpTest& no_input();
  OpTest& attr(const std::string& name, graph::AttrValue value);

  // Builds the one-node graph, runs it, returns the outputs.
  std::vector<Tensor> run(size_t num_outputs = 1, SessionOptions options = reference_options());
  // Only builds and shape-infers, returning the graph (to test inference and its errors).
  graph::Graph build(size_t num_outputs = 1) const;

  static SessionOptions reference_options() {
    SessionOptions o;
    o.kernels = KernelChoice::kReference;
    return o;
  }

 private:
  struct Input {
    std::optional<Tensor> tensor;
    bool constant = false;
  };
  std::string op_;
  std::vector<Input> inputs_;
  graph::Attributes attrs_;
};

// Deterministic uniform floats in [lo, hi).
std::vector<float> random_floats(size_t n, uint32_t seed, float lo = -1.0f, float hi = 1.0f);

// Element-wise |a - b| <= atol + rtol * |b| with a message naming the first bad index.
::testing::AssertionResult all_close(const std::vector<float>& actual, const std::vector<float>& expected,
                                     float atol = 1e-6f, float rtol = 1e-5f);

}  // namespace omni::testing
