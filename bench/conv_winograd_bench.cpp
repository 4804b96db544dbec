// Winograd F(4x4, 3x3) against im2col on the 3x3 stride-1 convolutions of ResNet18 at
// 1x3x224x224 and of the policy's ResNet trunk at 240x320 (one view), as FusedConv (bias +
// ReLU), both kernels called directly on the same shape, inputs and thread count:
//   ConvWinograd/<layer>/<im2col|winograd>/<isa>/threads:T
// GFLOPs count the direct convolution's 2 * K * C * 9 * out_h * out_w operations (so
// Winograd can pass 100% of peak); peak_frac is that over the measured FMA peak of the ISA
// (bench/fma_peak.h), per CPU second, as in kernels_bench.cpp.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "fma_peak.h"
#include "omni/graph/graph.h"
#include "omni/kernels/cpu_features.h"
#include "omni/kernels/registry.h"

namespace omni::bench {
namespace {

using kernels::Isa;

struct Layer3x3 {
  const char* name;
  int64_t channels, height, width;  // filters = channels
};

const Layer3x3 kLayers[] = {
    {"resnet18_56x56x64", 64, 56, 56},   {"resnet18_28x28x128", 128, 28, 28}, {"resnet18_14x14x256", 256, 14, 14},
    {"resnet18_7x7x512", 512, 7, 7},     {"policy_60x80x64", 64, 60, 80},     {"policy_30x40x128", 128, 30, 40},
    {"policy_15x20x256", 256, 15, 20},   {"policy_8x10x512", 512, 8, 10},
};

graph::Graph layer_graph(const Layer3x3& l) {
  graph::Graph g;
  const graph::ValueId x = g.add_input("x", DType::kFloat32, {1, l.channels, l.height, l.width});
  std::vector<float> w(static_cast<size_t>(l.channels * l.channels * 9));
  for (size_t i = 0; i < w.size(); ++i) w[i] = 0.01f * static_cast<float>(static_cast<int>(i % 7) - 3);
  const std::vector<float> b(static_cast<size_t>(l.channels), 0.1f);
  const graph::ValueId wv = g.add_constant("w", {l.channels, l.channels, 3, 3}, std::span<const float>(w));
  const graph::ValueId bv = g.add_constant("b", {l.channels}, std::span<const float>(b));
  const graph::ValueId y = g.add_value("y", DType::kFloat32, {});
  g.add_node("FusedConv", {x, wv, bv}, {y},
             {{"pads", std::vector<int64_t>{1, 1, 1, 1}}, {"activation", std::string("Relu")}});
  g.inputs = {x};
  g.outputs = {y};
  graph::infer_shapes(g);
  return g;
}

const kernels::Kernel* find_kernel(const std::string& name) {
  for (const kernels::Kernel* k : kernels::KernelRegistry::global().kernels_for("FusedConv")) {
    if (k->name == name) return k;
  }
  return nullptr;
}

void conv_3x3_bench(benchmark::State& state, Layer3x3 layer, std::string kernel_name, Isa isa, int threads) {
  const kernels::Kernel* kernel = find_kernel(kernel_name);
  if (!kernel) return state.SkipWithError("kernel not registered");
  const graph::Graph g = layer_graph(layer);
  const graph::Node& node = g.nodes.at(0);
  const std::unique_ptr<kernels::KernelState> ks = kernel->prepare(kernels::PrepareContext(g, node));
  std::vector<float> x(static_cast<size_t>(layer.channels * layer.height * layer.width), 0.5f);
  std::vector<float> y(x.size());
  const graph::Value& w = g.value(node.inputs[1]);
  const graph::Value& b = g.value(node.inputs[2]);
  const kernels::TensorRef inputs[] = {
      {DType::kFloat32, g.value(node.inputs[0]).shape, x.data(), static_cast<int64_t>(x.size())},
      {DType::kFloat32, w.shape, const_cast<std::byte*>(w.constant->data()), graph::numel(w.shape)},
      {DType::kFloat32, b.shape, const_cast<std::byte*>(b.constant->data()), graph::numel(b.shape)}};
  const kernels::TensorRef output{DType::kFloat32, g.value(node.outputs[0]).shape, y.data(),
                                  static_cast<int64_t>(y.size())};
  void* scratch = std::aligned_alloc(64, (ks->scratch_bytes + 127) / 64 * 64);
  const kernels::RunContext ctx{inputs, std::span<const kernels::TensorRef>(&output, 1), ks.get(), scratch, threads};
  state.SetLabel(kernel_name);
  kernel->run(ctx);  // warm-up
  const double cpu_start = process_cpu_seconds();
  for (auto _ : state) {
    kernel->run(ctx);
    benchmark::ClobberMemory();
  }
  const double cpu_seconds = process_cpu_seconds() - cpu_start;
  std::free(scratch);
  const double flops =
      2.0 * layer.channels * layer.channels * 9 * layer.height * layer.width * static_cast<double>(state.iterations());
  state.counters["GFLOPs"] = benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsRate);
  const double peak = peak_gflops_per_cpu_second(isa);
  if (peak > 0 && cpu_seconds > 0) state.counters["peak_frac"] = flops * 1e-9 / cpu_seconds / peak;
}

// Registered at start-up, beside kernels_bench.cpp's suites (same binary, its main()).
const bool kRegistered = [] {
  for (int threads : {1, 2}) {
    for (const Layer3x3& l : kLayers) {
      for (Isa isa : kernels::available_isas()) {
        if (isa == Isa::kReference) continue;
        const std::string isa_name(kernels::isa_name(isa));
        for (const char* variant : {"im2col", "winograd"}) {
          const std::string kernel = std::string(variant) == "im2col" ? "fused_conv_f32_im2col_gemm_" + isa_name
                                                                      : "fused_conv_f32_winograd_f43_" + isa_name;
          benchmark::RegisterBenchmark(("ConvWinograd/" + std::string(l.name) + "/" + variant + "/" + isa_name +
                                        "/threads:" + std::to_string(threads))
                                           .c_str(),
                                       conv_3x3_bench, l, kernel, isa, threads)
              ->UseRealTime()
              ->Unit(benchmark::kMicrosecond);
        }
      }
    }
  }
  return true;
}();

}  // namespace
}  // namespace omni::bench
