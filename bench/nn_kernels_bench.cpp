// Benchmarks of the non-GEMM kernels (kernels/simd/: pooling, attention, norms, elementwise)
// at the shapes of ResNet18 (1x3x224x224) and of the OminiAdapt policy (3 views x 240x320,
// d_model 512, 8 heads, 50 action queries over 3 x 8 x 10 + 1 = 241 tokens), each as one node
// through a Session with the reference kernels and with each ISA's, in the same run:
//   NN/<op>/<model>_<shape>/<ref|isa>/threads:T
// Counters: GBs (bytes of the inputs read and the output written, per second of wall-clock
// time) for the memory-bound ops, GFLOPs (2 Lq Lk (Dk + Dv) per head) for Attention. The
// label is the kernel the session chose. Registered at start-up beside kernels_bench.cpp's.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "omni/graph/graph.h"
#include "omni/kernels/cpu_features.h"
#include "omni/omni.h"

namespace omni::bench {
namespace {

using kernels::Isa;

struct NodeInput {
  graph::Shape shape;
  bool constant = false;
};

struct NodeBench {
  const char* name;  // <op>/<model>_<shape>
  const char* op;
  std::vector<NodeInput> inputs;
  graph::Attributes attrs;
  double flops = 0;  // per run; 0: report bandwidth instead
};

graph::Graph node_graph(const NodeBench& b) {
  graph::Graph g;
  std::vector<graph::ValueId> ins;
  for (size_t i = 0; i < b.inputs.size(); ++i) {
    const NodeInput& in = b.inputs[i];
    const std::string name = "in" + std::to_string(i);
    if (in.constant) {
      // Positive constants: BatchNorm's variance must be.
      const std::vector<float> v(static_cast<size_t>(graph::numel(in.shape)), 0.5f);
      ins.push_back(g.add_constant(name, in.shape, std::span<const float>(v)));
    } else {
      ins.push_back(g.add_input(name, DType::kFloat32, in.shape));
    }
  }
  const graph::ValueId y = g.add_value("y", DType::kFloat32, {});
  g.add_node(b.op, ins, {y}, b.attrs);
  g.outputs = {y};
  return g;
}

void node_bench(benchmark::State& state, const NodeBench& b, Isa isa, int threads) {
  const Isa saved = kernels::isa_cap();
  kernels::set_isa_cap(isa);
  SessionOptions options;
  options.threads = threads;
  options.kernels = isa == Isa::kReference ? KernelChoice::kReference : KernelChoice::kFastest;
  Session session = Session::from_graph(node_graph(b), options);
  kernels::set_isa_cap(saved);
  state.SetLabel(session.steps().at(0).kernel);
  double bytes = 0;
  for (size_t i = 0; i < session.num_inputs(); ++i) {
    TensorView in = session.input(i);
    float k = 0.1f;
    for (float& v : in.values<float>()) v = k = k * 1.37f > 1.0f ? -0.9f : k * 1.37f + 0.01f;
    bytes += static_cast<double>(in.numel()) * sizeof(float);
  }
  for (const NodeInput& in : b.inputs) {
    if (in.constant) bytes += static_cast<double>(graph::numel(in.shape)) * sizeof(float);
  }
  bytes += static_cast<double>(session.output(0).numel()) * sizeof(float);
  for (auto _ : state) session.run();
  const double runs = static_cast<double>(state.iterations());
  if (b.flops > 0) {
    state.counters["GFLOPs"] = benchmark::Counter(b.flops * runs * 1e-9, benchmark::Counter::kIsRate);
  } else {
    state.counters["GBs"] = benchmark::Counter(bytes * runs * 1e-9, benchmark::Counter::kIsRate);
  }
}

graph::Attributes window(int64_t k, int64_t s, int64_t p) {
  return {{"kernel_shape", std::vector<int64_t>{k, k}},
          {"strides", std::vector<int64_t>{s, s}},
          {"pads", std::vector<int64_t>{p, p, p, p}}};
}

NodeBench attention(const char* name, int64_t lq, int64_t lk) {
  constexpr int64_t kModel = 512, kHeads = 8;
  return {name,
          "Attention",
          {{{lq, 1, kModel}}, {{lk, 1, kModel}}, {{lk, 1, kModel}}},
          {{"num_heads", kHeads}},
          2.0 * static_cast<double>(lq * lk) * 2.0 * static_cast<double>(kModel)};
}

std::vector<NodeBench> benches() {
  const graph::Attributes last_axis = {{"axis", int64_t{-1}}};
  return {
      // ResNet18 at 1x3x224x224.
      {"MaxPool/resnet18_64x112x112_3x3s2", "MaxPool", {{{1, 64, 112, 112}}}, window(3, 2, 1)},
      {"GlobalAveragePool/resnet18_512x7x7", "GlobalAveragePool", {{{1, 512, 7, 7}}}, {}},
      {"BatchNormalization/resnet18_64x112x112",
       "BatchNormalization",
       {{{1, 64, 112, 112}}, {{64}, true}, {{64}, true}, {{64}, true}, {{64}, true}},
       {}},
      {"Relu/resnet18_64x112x112", "Relu", {{{1, 64, 112, 112}}}, {}},
      {"AddRelu/resnet18_64x56x56", "AddRelu", {{{1, 64, 56, 56}}, {{1, 64, 56, 56}}}, {}},
      {"Add/resnet18_channel_bias_64x56x56", "Add", {{{1, 64, 56, 56}}, {{64, 1, 1}, true}}, {}},
      // The policy: backbone on 3 views of 240x320, transformer of d_model 512.
      {"MaxPool/policy_3x64x120x160_3x3s2", "MaxPool", {{{3, 64, 120, 160}}}, window(3, 2, 1)},
      {"GlobalAveragePool/policy_3x512x8x10", "GlobalAveragePool", {{{3, 512, 8, 10}}}, {}},
      {"AveragePool/policy_3x64x60x80_3x3s1", "AveragePool", {{{3, 64, 60, 80}}}, window(3, 1, 1)},
      attention("Attention/policy_cross_50x241", 50, 241),
      attention("Attention/policy_self_241x241", 241, 241),
      attention("Attention/policy_decoder_self_50x50", 50, 50),
      {"LayerNormalization/policy_241x512",
       "LayerNormalization",
       {{{241, 1, 512}}, {{512}, true}, {{512}, true}},
       last_axis},
      {"LayerNormalization/policy_50x512",
       "LayerNormalization",
       {{{50, 1, 512}}, {{512}, true}, {{512}, true}},
       last_axis},
      {"Softmax/policy_scores_8x50x241", "Softmax", {{{8, 50, 241}}}, last_axis},
      {"Add/policy_residual_241x512", "Add", {{{241, 1, 512}}, {{241, 1, 512}}}, {}},
      {"Add/policy_ffn_bias_50x2048", "Add", {{{50, 1, 2048}}, {{2048}, true}}, {}},
      {"Relu/policy_ffn_50x2048", "Relu", {{{50, 1, 2048}}}, {}},
      {"Sigmoid/policy_gate_3x64x60x80", "Sigmoid", {{{3, 64, 60, 80}}}, {}},
  };
}

// Registered before main() runs benchmark::Initialize, like the BENCHMARK macros.
const bool registered = [] {
  static const std::vector<NodeBench> all = benches();
  for (int threads : {1, 2}) {
    for (const NodeBench& b : all) {
      for (Isa isa : kernels::available_isas()) {
        const std::string name = std::string("NN/") + b.name + "/" +
                                 (isa == Isa::kReference ? "ref" : std::string(kernels::isa_name(isa))) +
                                 "/threads:" + std::to_string(threads);
        benchmark::RegisterBenchmark(name.c_str(), node_bench, b, isa, threads)
            ->UseRealTime()
            ->Unit(benchmark::kMicrosecond);
      }
    }
  }
  return true;
}();

}  // namespace
}  // namespace omni::bench
