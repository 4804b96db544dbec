// SIMD MaxPool / AveragePool (1-D and 2-D windows) and GlobalMaxPool / GlobalAveragePool, on
// float32 NCHW, over the per-ISA plane functions of simd/pool.h. Threads take whole planes
// (n, c), so each output is computed by one fixed sequence whatever the thread count.
// Declined (the reference takes them): other dtypes, MaxPool's Indices output, 3-D windows.
#include "simd/pool.h"

#include <algorithm>

#include "omni/graph/spatial.h"
#include "omni/kernels/parallel_for.h"
#include "omni/kernels/registry.h"

namespace omni::kernels::simd {

#if defined(__x86_64__)
extern const PoolOps pool_avx2, pool_avx512;
#elif defined(__aarch64__)
extern const PoolOps pool_neon;
#endif

const PoolOps* pool_ops(Isa isa) {
  switch (isa) {
#if defined(__x86_64__)
    case Isa::kAvx2:
      return &pool_avx2;
    case Isa::kAvx512:
      return &pool_avx512;
#elif defined(__aarch64__)
    case Isa::kNeon:
      return &pool_neon;
#endif
    default:
      return nullptr;
  }
}

namespace {

enum class Pool { kMax, kAverage, kGlobalMax, kGlobalAverage };

struct SimdPoolState : KernelState {
  const PoolOps* ops = nullptr;
  Pool pool = Pool::kMax;
  PoolGeometry geometry;
  int64_t planes = 0, plane_in = 0, plane_out = 0;
};

template <Isa kIsa, Pool kPool>
bool supports_pool(const PrepareContext& ctx) {
  if (ctx.isa() != kIsa || !pool_ops(kIsa) || ctx.input(0).dtype != DType::kFloat32) return false;
  if constexpr (kPool == Pool::kMax || kPool == Pool::kAverage) {
    if (ctx.num_outputs() != 1 || ctx.input(0).shape.size() > 4) return false;  // Indices; 3-D
  }
  return true;
}

template <Isa kIsa, Pool kPool>
std::unique_ptr<KernelState> prepare_pool(const PrepareContext& ctx) {
  auto s = std::make_unique<SimdPoolState>();
  const graph::Shape& x = ctx.input(0).shape;
  s->ops = pool_ops(kIsa);
  s->pool = kPool;
  s->planes = x[0] * x[1];
  s->plane_in = graph::numel(graph::Shape(x.begin() + 2, x.end()));
  s->plane_out = graph::numel(graph::Shape(ctx.output(0).shape.begin() + 2, ctx.output(0).shape.end()));
  if constexpr (kPool == Pool::kMax || kPool == Pool::kAverage) {
    std::vector<graph::WindowAxis> axes =
        graph::window_geometry(ctx.node(), graph::Shape(x.begin() + 2, x.end()), ctx.node().attr_ints("kernel_shape"));
    axes = graph::pad_window_rank(std::move(axes), 2);
    const graph::WindowAxis& h = axes[0];
    const graph::WindowAxis& w = axes[1];
    PoolGeometry& g = s->geometry;
    g = {.in_h = h.input,
         .in_w = w.input,
         .out_h = h.output,
         .out_w = w.output,
         .kernel_h = h.kernel,
         .kernel_w = w.kernel,
         .stride_h = h.stride,
         .stride_w = w.stride,
         .dilation_h = h.dilation,
         .dilation_w = w.dilation,
         .pad_top = h.pad_begin,
         .pad_left = w.pad_begin,
         .pad_bottom = h.pad_end,
         .pad_right = w.pad_end,
         .count_include_pad = ctx.node().attr_int("count_include_pad", 0) != 0};
    // Column c is vector-safe when its first tap is at or after column 0 and its last tap
    // before in_w (the plane functions use blocks of whole vectors inside that range).
    g.vector_begin = (g.pad_left + g.stride_w - 1) / g.stride_w;
    const int64_t last_reach = g.in_w - 1 + g.pad_left - (g.kernel_w - 1) * g.dilation_w;
    g.vector_end = last_reach < 0 ? 0 : std::min(g.out_w, last_reach / g.stride_w + 1);
  }
  return s;
}

void run_pool(const RunContext& ctx) {
  const auto& s = ctx.state_as<SimdPoolState>();
  const float* x = ctx.inputs[0].as<const float>();
  float* y = ctx.outputs[0].as<float>();
  // Too little work for a second thread: one small plane set.
  const bool small = s.planes * s.plane_in < 16384;
  const int team = small ? 1 : ctx.threads;
  parallel_for(team, s.planes, [&](int64_t p) {
    const float* xp = x + p * s.plane_in;
    float* yp = y + p * s.plane_out;
    switch (s.pool) {
      case Pool::kMax:
        s.ops->max_plane(s.geometry, xp, yp);
        break;
      case Pool::kAverage:
        s.ops->average_plane(s.geometry, xp, yp);
        break;
      case Pool::kGlobalMax:
        *yp = s.ops->global_max(xp, s.plane_in);
        break;
      case Pool::kGlobalAverage:
        *yp = s.ops->global_average(xp, s.plane_in);
        break;
    }
  });
}

constexpr int kSimdPriority = 10;

#define OMNI_SIMD_POOL_KERNEL(id, op_type, pool_kind, suffix, isa)                   \
  OMNI_REGISTER_KERNEL(id##_simd_##suffix, {.op = op_type,                           \
                                            .name = "pool_f32_simd_" #suffix,        \
                                            .priority = kSimdPriority,               \
                                            .prepare = prepare_pool<isa, pool_kind>, \
                                            .run = run_pool,                         \
                                            .supports = supports_pool<isa, pool_kind>})
#define OMNI_SIMD_POOL_KERNELS(suffix, isa)                                               \
  OMNI_SIMD_POOL_KERNEL(max_pool, "MaxPool", Pool::kMax, suffix, isa);                    \
  OMNI_SIMD_POOL_KERNEL(average_pool, "AveragePool", Pool::kAverage, suffix, isa);        \
  OMNI_SIMD_POOL_KERNEL(global_max_pool, "GlobalMaxPool", Pool::kGlobalMax, suffix, isa); \
  OMNI_SIMD_POOL_KERNEL(global_average_pool, "GlobalAveragePool", Pool::kGlobalAverage, suffix, isa)

#if defined(__x86_64__)
OMNI_SIMD_POOL_KERNELS(avx2, Isa::kAvx2);
OMNI_SIMD_POOL_KERNELS(avx512, Isa::kAvx512);
#elif defined(__aarch64__)
OMNI_SIMD_POOL_KERNELS(neon, Isa::kNeon);
#endif

}  // namespace
}  // namespace omni::kernels::simd
