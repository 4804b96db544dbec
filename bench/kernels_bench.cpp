// Kernel benchmarks (Google Benchmark), each reporting GFLOP/s and the fraction of the
// measured FMA peak of its ISA and thread count:
//   FmaPeak/<isa>/threads:T                 the register-resident FMA loop (the peak itself)
//   Sgemm/<micro-kernel>/<shape>/threads:T  packed SGEMM, B prepacked, A packed per call; the
//                                           bf16_gemm_* kernels too (operands rounded to
//                                           bfloat16 when packed: vdpbf16ps does two
//                                           multiply-adds per lane, so up to 2x the FMA peak)
//   Sgemm/eigen_<isa>/<shape>/threads:T     Eigen's matrix product at the same shapes, the peer
//                                           (eigen_sgemm_peer.cpp)
//   Conv/<resnet18 layer>/<ref|isa>/threads:T
//                                           each distinct conv of ResNet18 at 1x3x224x224, as a
//                                           FusedConv (bias + ReLU) through a Session, with the
//                                           reference kernels or the optimized ones of an ISA
// Conv GFLOP/s count the direct convolution's 2 * M * K * out_h * out_w operations.
// Smoke mode (ctest): --benchmark_min_time=0.01 and a filter.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "eigen_sgemm_peer.h"
#include "fma_peak.h"
#include "gemm/sgemm.h"
#include "gemm/sgemm_microkernels.h"
#include "omni/graph/graph.h"
#include "omni/kernels/cpu_features.h"
#include "omni/omni.h"

namespace omni::bench {
namespace {

using kernels::Isa;

Isa best_isa() { return kernels::available_isas().back(); }

void fma_peak(benchmark::State& state, Isa isa, int threads) {
  constexpr int64_t kIterations = 200'000;
  double flops = 0.0;
  const double cpu_start = process_cpu_seconds();
  for (auto _ : state) {
    double done = 0.0;
#pragma omp parallel num_threads(threads) reduction(+ : done)
    {
      float sink = 0.0f;
      done += fma_peak_flops(isa, kIterations, &sink);
      benchmark::DoNotOptimize(sink);
    }
    flops = done;
  }
  set_counters(state, flops, isa, process_cpu_seconds() - cpu_start);
}

// Transformer linear layers (tokens x features) and ResNet18 convs as GEMMs (filters x pixels
// x window).
const std::vector<GemmShape> kGemmShapes = {
    {"attn_proj_128x512x512", 128, 512, 512},   {"ffn_up_128x2048x512", 128, 2048, 512},
    {"ffn_down_128x512x2048", 128, 512, 2048},  {"decode_1x512x512", 1, 512, 512},
    {"square_256", 256, 256, 256},              {"square_1024", 1024, 1024, 1024},
    {"resnet_l1_64x3136x576", 64, 3136, 576},   {"resnet_l3_256x196x2304", 256, 196, 2304},
    {"resnet_l4_512x49x4608", 512, 49, 4608},
};

void sgemm_bench(benchmark::State& state, const kernels::gemm::SgemmMicroKernelInfo* uk, GemmShape shape,
                 int threads) {
  using namespace kernels::gemm;
  const SgemmPlan plan(uk, shape.m, shape.n, shape.k);
  std::vector<float> a(static_cast<size_t>(shape.m * shape.k), 0.5f), b(static_cast<size_t>(shape.k * shape.n), 0.25f);
  std::vector<float> c(static_cast<size_t>(shape.m * shape.n));
  AlignedFloats packed_b(plan.packed_b_floats()), scratch(plan.packed_a_floats());
  // int8 kernels: B's weights as quantized bytes (A's floats are quantized as they are packed).
  const std::vector<int8_t> b_s8(b.size(), 32);
  MatrixView b_view{b.data(), shape.n, 1};
  if (uk->operands == PackedOperands::kU8S8Quads) b_view = {.row_stride = shape.n, .s8 = b_s8.data()};
  plan.pack_b(b_view, packed_b.data());
  const SgemmEpilogue ep;
  const double cpu_start = process_cpu_seconds();
  for (auto _ : state) {
    sgemm(plan, {a.data(), shape.k, 1}, nullptr, {}, packed_b.data(), c.data(), shape.n, ep, scratch.data(), threads);
    benchmark::ClobberMemory();
  }
  set_counters(state, 2.0 * shape.m * shape.n * shape.k, uk->isa, process_cpu_seconds() - cpu_start);
}

struct ConvLayer {
  const char* name;
  int64_t channels, size, filters, kernel, stride;  // square input and kernel
};

// The distinct convolutions of ResNet18 at 224x224 (pad = kernel / 2).
const ConvLayer kResNet18Convs[] = {
    {"conv1_7x7s2_3to64", 3, 224, 64, 7, 2},          {"layer1_3x3_64", 64, 56, 64, 3, 1},
    {"layer2_3x3s2_64to128", 64, 56, 128, 3, 2},      {"layer2_3x3_128", 128, 28, 128, 3, 1},
    {"layer2_down_1x1s2_64to128", 64, 56, 128, 1, 2}, {"layer3_3x3s2_128to256", 128, 28, 256, 3, 2},
    {"layer3_3x3_256", 256, 14, 256, 3, 1},           {"layer3_down_1x1s2_128to256", 128, 28, 256, 1, 2},
    {"layer4_3x3s2_256to512", 256, 14, 512, 3, 2},    {"layer4_3x3_512", 512, 7, 512, 3, 1},
    {"layer4_down_1x1s2_256to512", 256, 14, 512, 1, 2},
};

graph::Graph conv_graph(const ConvLayer& l) {
  graph::Graph g;
  const graph::ValueId x = g.add_input("x", DType::kFloat32, {1, l.channels, l.size, l.size});
  std::vector<float> w(static_cast<size_t>(l.filters * l.channels * l.kernel * l.kernel), 0.01f);
  std::vector<float> b(static_cast<size_t>(l.filters), 0.1f);
  const graph::ValueId wv = g.add_constant("w", {l.filters, l.channels, l.kernel, l.kernel}, std::span<const float>(w));
  const graph::ValueId bv = g.add_constant("b", {l.filters}, std::span<const float>(b));
  const graph::ValueId y = g.add_value("y", DType::kFloat32, {});
  const int64_t pad = l.kernel / 2;
  g.add_node("FusedConv", {x, wv, bv}, {y},
             {{"strides", std::vector<int64_t>{l.stride, l.stride}},
              {"pads", std::vector<int64_t>{pad, pad, pad, pad}},
              {"activation", std::string("Relu")}});
  g.outputs = {y};
  return g;
}

void conv_bench(benchmark::State& state, ConvLayer layer, Isa isa, int threads) {
  const Isa saved = kernels::isa_cap();
  kernels::set_isa_cap(isa);
  SessionOptions options;
  options.threads = threads;
  options.kernels = isa == Isa::kReference ? KernelChoice::kReference : KernelChoice::kFastest;
  Session session = Session::from_graph(conv_graph(layer), options);
  kernels::set_isa_cap(saved);
  state.SetLabel(session.steps().at(0).kernel);
  for (float& v : session.input(0).values<float>()) v = 0.5f;
  const double cpu_start = process_cpu_seconds();
  for (auto _ : state) session.run();
  const double cpu_seconds = process_cpu_seconds() - cpu_start;
  const int64_t out = (layer.size + 2 * (layer.kernel / 2) - layer.kernel) / layer.stride + 1;
  const double flops = 2.0 * layer.filters * layer.channels * layer.kernel * layer.kernel * out * out;
  set_counters(state, flops, isa == Isa::kReference ? best_isa() : isa, cpu_seconds);
}

void register_all() {
  const std::vector<Isa> isas = kernels::available_isas();
  for (int threads : {1, 2}) {
    const std::string t = "/threads:" + std::to_string(threads);
    for (Isa isa : isas) {
      if (isa == Isa::kReference) continue;
      benchmark::RegisterBenchmark(("FmaPeak/" + std::string(kernels::isa_name(isa)) + t).c_str(), fma_peak, isa,
                                   threads)
          ->UseRealTime();
    }
    for (const auto* uk : kernels::gemm::all_sgemm_microkernels()) {
      // (The int8 kernel with the weights in A, the convolutions', packs them at load: the
      // whole-model benchmarks time it.)
      if (!kernels::gemm::runs_here(*uk) || uk->operands == kernels::gemm::PackedOperands::kS8U8Quads) continue;
      for (const GemmShape& s : kGemmShapes) {
        benchmark::RegisterBenchmark(("Sgemm/" + std::string(uk->name) + "/" + s.name + t).c_str(), sgemm_bench, uk, s,
                                     threads)
            ->UseRealTime()
            ->Unit(benchmark::kMicrosecond);
      }
    }
    register_eigen_sgemm(kGemmShapes, threads);
    for (const ConvLayer& l : kResNet18Convs) {
      for (Isa isa : isas) {
        benchmark::RegisterBenchmark(("Conv/" + std::string(l.name) + "/" +
                                      (isa == Isa::kReference ? "ref" : std::string(kernels::isa_name(isa))) + t)
                                         .c_str(),
                                     conv_bench, l, isa, threads)
            ->UseRealTime()
            ->Unit(benchmark::kMillisecond);
      }
    }
  }
}

}  // namespace

// GFLOPs: per second of wall-clock time (what a caller sees). peak_frac: GFLOP per second of
// process CPU time over the FMA loop's GFLOP per CPU second of one core, so the fraction of
// the peak of the cores the benchmark kept busy (with 2 threads: of 2 cores' peak; threads
// spinning at a barrier count as busy). Time slices taken by other processes on a shared
// machine count in neither. `cpu_seconds` is the process CPU time of the timed loop.
void set_counters(benchmark::State& state, double flops_per_iteration, Isa isa, double cpu_seconds) {
  const double flops = flops_per_iteration * static_cast<double>(state.iterations());
  state.counters["GFLOPs"] = benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsRate);
  const double peak = peak_gflops_per_cpu_second(isa);
  if (peak > 0 && cpu_seconds > 0) state.counters["peak_frac"] = flops * 1e-9 / cpu_seconds / peak;
}

}  // namespace omni::bench

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  omni::bench::register_all();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
