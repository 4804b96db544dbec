#include "op_test.h"

#include <cmath>
#include <random>
#include <sstream>

namespace omni::testing {

Tensor Tensor::boolean(Shape shape, const std::vector<bool>& v) {
  Tensor t{DType::kBool, std::move(shape), std::vector<uint8_t>(v.size())};
  for (size_t i = 0; i < v.size(); ++i) t.bytes[i] = v[i] ? 1 : 0;
  return t;
}

OpTest& OpTest::input(Tensor t) {
  inputs_.push_back({std::move(t), false});
  return *this;
}
OpTest& OpTest::constant(Tensor t) {
  inputs_.push_back({std::move(t), true});
  return *this;
}
OpTest& OpTest::no_input() {
  inputs_.push_back({std::nullopt, false});
  return *this;
}
OpTest& OpTest::attr(const std::string& name, graph::AttrValue value) {
  attrs_[name] = std::move(value);
  return *this;
}

graph::Graph OpTest::build(size_t num_outputs) const {
  graph::Graph g;
  std::vector<graph::ValueId> ins;
  for (size_t i = 0; i < inputs_.size(); ++i) {
    const Input& in = inputs_[i];
    const std::string name = "in" + std::to_string(i);
    if (!in.tensor) {
      ins.push_back(graph::kNoValue);
    } else if (in.constant) {
      ins.push_back(g.add_constant(name, in.tensor->dtype, in.tensor->shape,
                                   graph::TensorData::copy_bytes(reinterpret_cast<const std::byte*>(in.tensor->bytes.data()),
                                                                 in.tensor->bytes.size())));
    } else {
      ins.push_back(g.add_input(name, in.tensor->dtype, in.tensor->shape));
    }
  }
  std::vector<graph::ValueId> outs;
  for (size_t i = 0; i < num_outputs; ++i) outs.push_back(g.add_value("out" + std::to_string(i), DType::kFloat32, {}));
  g.add_node(op_, ins, outs, attrs_, "node");
  g.outputs = outs;
  graph::infer_shapes(g);
  return g;
}

std::vector<Tensor> OpTest::run(size_t num_outputs, SessionOptions options) {
  Session session = Session::from_graph(build(num_outputs), options);
  size_t fed = 0;
  for (const Input& in : inputs_) {
    if (!in.tensor || in.constant) continue;
    TensorView view = session.input(fed++);
    if (!in.tensor->bytes.empty()) std::memcpy(view.data(), in.tensor->bytes.data(), in.tensor->bytes.size());
  }
  auto read_outputs = [&] {
    std::vector<Tensor> outs;
    for (size_t i = 0; i < session.num_outputs(); ++i) {
      TensorView v = session.output(i);
      Tensor t{v.dtype(), Shape(v.shape().begin(), v.shape().end()), std::vector<uint8_t>(v.bytes())};
      if (v.bytes()) std::memcpy(t.bytes.data(), v.data(), v.bytes());
      outs.push_back(std::move(t));
    }
    return outs;
  };
  session.run();
  const std::vector<Tensor> first = read_outputs();
  // A kernel must write every output element on every run: poison the outputs and run
  // again; the results must be bitwise the same.
  for (size_t i = 0; i < session.num_outputs(); ++i) {
    TensorView v = session.output(i);
    if (v.bytes()) std::memset(v.data(), 0xA5, v.bytes());
  }
  session.run();
  std::vector<Tensor> second = read_outputs();
  for (size_t i = 0; i < first.size(); ++i) {
    EXPECT_EQ(first[i].bytes, second[i].bytes) << op_ << ": output " << i << " differs between two runs";
  }
  return second;
}

std::vector<float> random_floats(size_t n, uint32_t seed, float lo, float hi) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> dist(lo, hi);
  std::vector<float> v(n);
  for (float& x : v) x = dist(rng);
  return v;
}

::testing::AssertionResult all_close(const std::vector<float>& actual, const std::vector<float>& expected, float atol,
                                     float rtol) {
  if (actual.size() != expected.size()) {
    return ::testing::AssertionFailure() << "size " << actual.size() << " != expected size " << expected.size();
  }
  for (size_t i = 0; i < actual.size(); ++i) {
    const float a = actual[i], e = expected[i];
    const bool both_nan = std::isnan(a) && std::isnan(e);
    if (!both_nan && a != e && !(std::fabs(a - e) <= atol + rtol * std::fabs(e))) {
      return ::testing::AssertionFailure() << "at index " << i << ": " << a << " vs expected " << e
                                           << " (|diff| = " << std::fabs(a - e) << ")";
    }
  }
  return ::testing::AssertionSuccess();
}

}  // namespace omni::testing
