// omni-demo-model: writes a small image classifier (conv-bn-relu-pool, conv-relu,
// global pool, gemm, softmax) with seeded random weights, built directly in the IR: the
// newcomer's first model file, and a fixture for the tools' tests.
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "omni/graph/graph.h"
#include "omni/graph/model_file.h"

namespace {

constexpr const char* kUsage = R"(usage: omni-demo-model -o OUT.omni [--seed N] [--size S]

Writes a small demo CNN: input "image" float32[1, 3, S, S] (default S = 64), output
"probabilities" float32[1, 10].

options:
  -o, --output FILE  where to write the model (required)
  --seed N           seed for the random weights (default 1)
  --size S           input height and width, 8..1024 (default 64)
  -h, --help         show this help
)";

using omni::graph::Graph;
using omni::graph::ValueId;

class Builder {
 public:
  explicit Builder(uint32_t seed) : rng_(seed) {}
  Graph graph;

  ValueId weights(const std::string& name, omni::graph::Shape shape, float scale) {
    std::uniform_real_distribution<float> dist(-scale, scale);
    std::vector<float> v(static_cast<size_t>(omni::graph::numel(shape)));
    for (float& x : v) x = dist(rng_);
    return graph.add_constant<float>(name, std::move(shape), v);
  }
  ValueId filled(const std::string& name, int64_t n, float lo, float hi) {
    std::uniform_real_distribution<float> dist(lo, hi);
    std::vector<float> v(static_cast<size_t>(n));
    for (float& x : v) x = dist(rng_);
    return graph.add_constant<float>(name, {n}, v);
  }
  ValueId node(const std::string& op, const std::string& name, std::vector<ValueId> inputs,
               omni::graph::Attributes attrs = {}) {
    const ValueId out = graph.add_value(name, omni::DType::kFloat32, {});
    graph.add_node(op, std::move(inputs), {out}, std::move(attrs), name);
    return out;
  }

 private:
  std::mt19937 rng_;
};

Graph build(uint32_t seed, int64_t size) {
  Builder b(seed);
  const ValueId image = b.graph.add_input("image", omni::DType::kFloat32, {1, 3, size, size});
  const std::vector<int64_t> pad1 = {1, 1, 1, 1};
  ValueId x = b.node("Conv", "conv1", {image, b.weights("conv1.weight", {16, 3, 3, 3}, 0.3f)},
                     {{"kernel_shape", std::vector<int64_t>{3, 3}}, {"pads", pad1}});
  x = b.node("BatchNormalization", "bn1",
             {x, b.filled("bn1.scale", 16, 0.5f, 1.5f), b.filled("bn1.bias", 16, -0.1f, 0.1f),
              b.filled("bn1.mean", 16, -0.1f, 0.1f), b.filled("bn1.var", 16, 0.5f, 1.5f)});
  x = b.node("Relu", "relu1", {x});
  x = b.node("MaxPool", "pool1", {x}, {{"kernel_shape", std::vector<int64_t>{2, 2}}, {"strides", std::vector<int64_t>{2, 2}}});
  x = b.node("Conv", "conv2", {x, b.weights("conv2.weight", {32, 16, 3, 3}, 0.1f), b.filled("conv2.bias", 32, -0.1f, 0.1f)},
             {{"kernel_shape", std::vector<int64_t>{3, 3}}, {"pads", pad1}, {"strides", std::vector<int64_t>{2, 2}}});
  x = b.node("Relu", "relu2", {x});
  x = b.node("GlobalAveragePool", "gap", {x});
  x = b.node("Flatten", "flatten", {x});
  x = b.node("Gemm", "fc", {x, b.weights("fc.weight", {10, 32}, 0.3f), b.filled("fc.bias", 10, -0.1f, 0.1f)},
             {{"transB", int64_t{1}}});
  b.graph.values[x].name = "logits";
  const ValueId probs = b.node("Softmax", "probabilities", {x}, {{"axis", int64_t{1}}});
  b.graph.outputs = {probs};
  b.graph.metadata["producer"] = std::string("omni-demo-model");
  b.graph.metadata["model_name"] = std::string("demo_cnn");
  b.graph.metadata["seed"] = int64_t{seed};
  omni::graph::infer_shapes(b.graph);
  return std::move(b.graph);
}

[[noreturn]] void usage_error(const std::string& message) {
  std::fprintf(stderr, "omni-demo-model: %s\n(see omni-demo-model --help)\n", message.c_str());
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  std::string out;
  uint32_t seed = 1;
  int64_t size = 64;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) usage_error(a + " needs a value");
      return argv[++i];
    };
    if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "-o" || a == "--output") {
      out = next();
    } else if (a == "--seed" || a == "--size") {
      const std::string v = next();
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      const bool is_seed = a == "--seed";
      if (end == v.c_str() || *end || n < (is_seed ? 0 : 8) || n > (is_seed ? INT32_MAX : 1024)) {
        usage_error(a + ": bad value '" + v + "'");
      }
      if (is_seed) seed = static_cast<uint32_t>(n); else size = n;
    } else {
      usage_error("unknown argument '" + a + "'");
    }
  }
  if (out.empty()) usage_error("no output file given (-o OUT.omni)");
  try {
    const Graph g = build(seed, size);
    omni::graph::write_model_file(g, out);
    std::printf("wrote %s: %zu nodes, %zu values, input image[1, 3, %lld, %lld], output probabilities[1, 10]\n",
                out.c_str(), g.nodes.size(), g.values.size(), static_cast<long long>(size), static_cast<long long>(size));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "omni-demo-model: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
