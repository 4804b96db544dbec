// Conv and FusedConv (Y = act(Conv(X, W, B) + R)) 3x3, stride 1, dilation 1, group 1, float32,
// by Winograd F(4x4, 3x3) (transforms: winograd_transform.h). Per 4 x 4 output tile:
//   U[p] = (G g G^T)[p]         [K filters x C channels] for each of the 36 points p, at load,
//                               packed as the A operand of the SGEMM micro-kernels (sgemm.h)
//   V[p] = (B^T d B)[p]         [C x tiles], written straight into packed B panels
//   M[p] = U[p] V[p]            36 GEMMs on the SGEMM micro-kernels
//   Y    = A^T M A + bias (+ R) (ReLU), written to the output as each tile row segment is
//                               finished, so Y is written once.
// Tiles run over (image, tile row, tile column) of the whole batch, so batches share GEMMs.
// Borders (any pads, H and W not multiples of 4) are masked loads and stores in the
// transforms: the input is never copied.
//
// Blocking and threads. The scratch holds V and M for a block of whole B panels (NR tiles),
// sized so that they stay near L2 (kBlockBytes). The work on one panel is
//   1. input transform: tasks (panel, channel) -> the panel's V;
//   2. GEMM + output transform: tasks (panel, chunk of filters), each with its own M area,
//      do the 36 GEMMs of their chunk x panel, then the output transform and epilogue.
// Where the layer has enough panels to share whole (at least two per thread, or as many per
// thread), each thread does both for a contiguous run of the layer's panels (and then for
// panels left at the end of the others' runs: parallel_for.h), one panel after the other
// through a V slot of its own (so a block needs a panel per thread): the panel's V
// is still in its core's L2 when the GEMMs read it, no barrier is needed, and a thread's
// tiles are mostly of the images its core wrote in the layer before (ResNet18's 56x56 layers
// 17% faster at 2 threads, 7% at 1; the policy's 60x80 and 30x40 ones 10-25% at 2 threads).
// Otherwise (few panels: the smaller
// maps) the tiles go in blocks, and per block each step is one parallel loop, panel-major
// and cut into contiguous runs of equal cost (balanced_share.h: the last panel may hold a few
// tiles only) at the same panels, so a thread still transforms the panels it then
// multiplies. Either way V stays in the core that wrote it (writing lines another core holds
// costs ~10x, and reading them ~2x, on the 2-core machines we measure on).
// Block, chunk and panel sizes come from the shape and the micro-kernel only, never the
// thread count, and every output element is one fixed sequence of operations whichever
// thread runs it: outputs are bitwise identical for any thread count and from run to run.
//
// Accuracy. Winograd's transforms (entries up to 5 in B, 8 in A) add rounding error beyond a
// direct sum's, by a constant factor rather than one growing with C. With u = 2^-24 and
// S = sum |w| |x| + |b| + |r| per output, tests/kernels/conv_winograd_test.cpp requires
// |Y - reference| <= (128 + C) u S and measures at most ~50 u S (C = 1 ... 300).
//
// Selection (priority above im2col, kWinogradPriority): only where it beats im2col, measured
// with bench/conv_winograd_bench.cpp; see winograd_wins() below. Everything else (strided,
// dilated, grouped, non-3x3, few tiles) stays with the im2col / reference kernels.
#include <algorithm>
#include <string>

#include "omni/graph/spatial.h"
#include "omni/kernels/cpu_features.h"
#include "omni/kernels/parallel_for.h"
#include "omni/kernels/registry.h"
#include "sgemm.h"
#include "winograd_transform.h"

namespace omni::kernels {
namespace {

using gemm::SgemmPlan;
using gemm::WinogradF43Transforms;

constexpr int64_t kPoints = 36;
constexpr int kMaxLanes = 16;
constexpr int kMaxNr = 32;
// V and M of one tile block. A GEMM task reads one panel of V (36 C NR floats) and writes its
// own M, which stay in L2; the whole block lives in L3. 1 MiB and 4 MiB blocks ran equally
// fast at 1 thread (bench/, Zen 5); larger blocks mean fewer barriers (two per block).
constexpr double kBlockBytes = 1 << 22;
// Tasks per block wanted in the GEMM loop: 2 threads balance within ~5% over 16.
constexpr int64_t kMinGemmTasks = 16;

const WinogradF43Transforms* transforms_for(Isa isa) {
  switch (isa) {
#if defined(__x86_64__)
    case Isa::kAvx2: return &gemm::winograd_f43_avx2;
    case Isa::kAvx512: return &gemm::winograd_f43_avx512;
#endif
#if defined(__aarch64__)
    case Isa::kNeon: return &gemm::winograd_f43_neon;
#endif
    default: return nullptr;
  }
}

struct WinogradState : KernelState {
  const WinogradF43Transforms* tf = nullptr;
  SgemmPlan plan;  // one GEMM of a block: M = filters, N = block tiles, K = channels
  gemm::AlignedFloats packed_u;
  size_t u_stride = 0, v_stride = 0;  // floats between the packed operands of two points
  int64_t batch = 0, channels = 0, filters = 0;
  int64_t in_h = 0, in_w = 0, out_h = 0, out_w = 0, pad_top = 0, pad_left = 0;
  int64_t tiles_h = 0, tiles_w = 0, tiles = 0;  // tiles: of the whole batch
  int64_t block_panels = 0, blocks = 0;
  int64_t chunk_rows = 0, chunks = 0;  // filters per GEMM task (a multiple of MR)
  size_t m_point_stride = 0;           // M of one task: [36][chunk_rows][NR], points this far apart
  size_t m_task_floats = 0;
  bool has_bias = false, has_residual = false, relu = false;
};

std::vector<graph::WindowAxis> conv_axes(const PrepareContext& ctx) {
  const graph::Shape& x = ctx.input(0).shape;
  const graph::Shape& w = ctx.input(1).shape;
  return graph::window_geometry(ctx.node(), graph::Shape(x.begin() + 2, x.end()),
                                std::vector<int64_t>(w.begin() + 2, w.end()));
}

// A stride (in floats) of whole cache lines, an odd number of them: the transforms touch all
// 36 points of a tile at once, which at a stride of a multiple of 4 KiB would all fall in
// the same L1 sets.
size_t odd_cache_lines(size_t floats) {
  size_t lines = (floats + 15) / 16;
  return (lines | 1) * 16;
}

// Whether the kernel can run the node at all (prepare and run accept it).
bool winograd_applies(const PrepareContext& ctx, Isa isa) {
  if (!transforms_for(isa) || !gemm::sgemm_microkernel(isa)) return false;
  const graph::Shape& x = ctx.input(0).shape;
  const graph::Shape& w = ctx.input(1).shape;
  if (x.size() != 4 || w.size() != 4 || w[2] != 3 || w[3] != 3) return false;
  if (ctx.input(0).dtype != DType::kFloat32 || ctx.input(1).dtype != DType::kFloat32) return false;
  if (!ctx.input(1).is_constant() || (ctx.has_input(2) && !ctx.input(2).is_constant())) return false;
  if (ctx.node().attr_int("group", 1) != 1) return false;
  if (ctx.node().op == "FusedConv") {
    const std::string activation = ctx.node().attr_string("activation", "");
    if (!activation.empty() && activation != "Relu") return false;
  }
  for (const graph::WindowAxis& a : conv_axes(ctx)) {
    if (a.stride != 1 || a.dilation != 1 || a.output < 1) return false;
  }
  return true;
}

int64_t tile_count(const PrepareContext& ctx) {
  const std::vector<graph::WindowAxis> axes = conv_axes(ctx);
  return ctx.input(0).shape[0] * gemm::ceil_div(axes[0].output, 4) * gemm::ceil_div(axes[1].output, 4);
}

int64_t padded(int64_t n, int64_t to) { return gemm::ceil_div(n, to) * to; }

// The micro-kernel of the 36 GEMMs (M = filters, N = tiles). On AVX-512 the 32-wide kernels
// pad a small tile count a lot; the AVX2 6 x 16 kernel (every AVX-512 CPU has AVX2) wastes
// less there but runs at about half the FMA rate (Zen 5, bench/ FmaPeak): it is taken when
// its padded columns cost less, counting a 32-wide column as 1 / 1.75 of a 16-wide one (the
// 32-wide kernels reach a smaller fraction of their peak on these short GEMMs). At 16 tiles
// (14x14x256) the two measured the same within noise.
const gemm::SgemmMicroKernelInfo* winograd_microkernel(Isa isa, int64_t filters, [[maybe_unused]] int64_t tiles) {
  const gemm::SgemmMicroKernelInfo* uk = gemm::sgemm_microkernel(isa, filters);
#if defined(__x86_64__)
  constexpr double kAvx512OverAvx2 = 1.75;
  if (isa == Isa::kAvx512 && isa_available(Isa::kAvx2)) {
    const gemm::SgemmMicroKernelInfo* narrow = gemm::sgemm_microkernel(Isa::kAvx2, filters);
    if (uk && narrow && padded(tiles, narrow->nr) * kAvx512OverAvx2 < static_cast<double>(padded(tiles, uk->nr))) {
      return narrow;
    }
  }
#endif
  return uk;
}

// Where Winograd beats im2col (bench/conv_winograd_bench.cpp: ResNet18's and the policy's 3x3
// layers, Zen 5, AVX2 and AVX-512): with C, K >= 64 it runs at 1.2-2x the FMA peak in
// direct-convolution-equivalent FLOPs where its GEMMs' tile columns fill their NR-wide
// panels, against 0.6-0.8x for im2col. A 4 x 4 tile is one GEMM column, so few tiles (7x7
// and 8x10 maps: 4 and 6 tiles) leave most of a panel empty and lose 2-3x to im2col; at half
// full (14x14 on 32-wide panels) the two tie. Rule: tiles fill more than half their panels
// (with the micro-kernel above), and C, K >= 32 (with few channels the transforms, not the
// GEMMs, take the time; the threshold is conservative, not measured below 64). NEON (8-wide
// panels) follows the same rule, unmeasured: no aarch64 machine here, only qemu.
bool winograd_wins(int64_t channels, int64_t filters, int64_t tiles, int64_t nr) {
  return channels >= 32 && filters >= 32 && 2 * tiles > padded(tiles, nr);
}

template <Isa kIsa> bool supports_winograd(const PrepareContext& ctx) {
  if (ctx.isa() != kIsa || !winograd_applies(ctx, kIsa)) return false;
  const int64_t filters = ctx.input(1).shape[0], tiles = tile_count(ctx);
  return winograd_wins(ctx.input(0).shape[1], filters, tiles, winograd_microkernel(kIsa, filters, tiles)->nr);
}

template <Isa kIsa> std::unique_ptr<KernelState> prepare_winograd(const PrepareContext& ctx) {
  ctx.require(winograd_applies(ctx, kIsa), "not a float32 3x3 stride-1 conv the Winograd kernel runs");
  auto s = std::make_unique<WinogradState>();
  const graph::Shape& x = ctx.input(0).shape;
  const std::vector<graph::WindowAxis> axes = conv_axes(ctx);
  s->tf = transforms_for(kIsa);
  s->batch = x[0];
  s->channels = x[1];
  s->filters = ctx.input(1).shape[0];
  s->in_h = axes[0].input, s->in_w = axes[1].input;
  s->out_h = axes[0].output, s->out_w = axes[1].output;
  s->pad_top = axes[0].pad_begin, s->pad_left = axes[1].pad_begin;
  s->tiles_h = gemm::ceil_div(s->out_h, 4), s->tiles_w = gemm::ceil_div(s->out_w, 4);
  s->tiles = s->batch * s->tiles_h * s->tiles_w;
  s->has_bias = ctx.has_input(2);
  s->has_residual = ctx.has_input(3);
  s->relu = ctx.node().attr_string("activation", "") == "Relu";

  const gemm::SgemmMicroKernelInfo* uk = winograd_microkernel(kIsa, s->filters, s->tiles);
  const int64_t mr = uk->mr, nr = uk->nr;
  ctx.require(nr <= kMaxNr && nr % s->tf->lanes == 0 && s->tf->lanes <= kMaxLanes,
              "micro-kernel and transform widths disagree");
  // Blocks of whole panels, as many as fit kBlockBytes (at least one), spread evenly.
  const int64_t panels = gemm::ceil_div(s->tiles, nr);
  const double panel_bytes = static_cast<double>(kPoints * (s->channels + s->filters) * nr) * sizeof(float);
  const int64_t max_panels = std::max<int64_t>(1, static_cast<int64_t>(kBlockBytes / panel_bytes));
  s->blocks = gemm::ceil_div(panels, max_panels);
  s->block_panels = gemm::ceil_div(panels, s->blocks);
  // Filter chunks: enough GEMM tasks per block, each a whole number of MR rows.
  const int64_t chunks_wanted = gemm::ceil_div(kMinGemmTasks, s->block_panels);
  s->chunk_rows = std::max(mr, gemm::ceil_div(gemm::ceil_div(s->filters, chunks_wanted), mr) * mr);
  s->chunks = gemm::ceil_div(s->filters, s->chunk_rows);
  s->m_point_stride = odd_cache_lines(static_cast<size_t>(s->chunk_rows * nr));
  // The output transform reads whole vectors: up to L - 1 floats past a task's last row,
  // kept inside the task's own area (another task may be writing the next one).
  s->m_task_floats = kPoints * s->m_point_stride + kMaxLanes;

  s->plan = SgemmPlan(uk, s->filters, s->block_panels * nr, s->channels);
  s->u_stride = s->plan.packed_a_floats();
  s->v_stride = odd_cache_lines(s->plan.packed_b_floats());
  // U[p] = G g G^T for every filter and channel, then each point's [K x C] packed.
  const float* w = ctx.input(1).constant->as<float>();
  s->set_packed(1);
  const int64_t filter_channels = s->filters * s->channels;
  std::vector<float> u(static_cast<size_t>(kPoints * filter_channels));
  float tile[kPoints];
  for (int64_t i = 0; i < filter_channels; ++i) {
    gemm::winograd_f43_weight_transform(w + i * 9, tile);
    for (int64_t p = 0; p < kPoints; ++p) u[static_cast<size_t>(p * filter_channels + i)] = tile[p];
  }
  s->packed_u = gemm::AlignedFloats(kPoints * s->u_stride);
  for (int64_t p = 0; p < kPoints; ++p) {
    s->plan.pack_a({u.data() + p * filter_channels, s->channels, 1}, s->packed_u.data() + p * s->u_stride);
  }
  const size_t m_floats = static_cast<size_t>(s->chunks * s->block_panels) * s->m_task_floats;
  s->scratch_bytes = (kPoints * s->v_stride + m_floats) * sizeof(float);
  return s;
}

// Where tile t (of the whole batch) lies: its image, its first output pixel.
struct TilePos {
  int64_t image = 0, oy = 0, ox = 0;
};
TilePos tile_pos(const WinogradState& s, int64_t t) {
  const int64_t per_image = s.tiles_h * s.tiles_w;
  const int64_t rem = t % per_image;
  return {t / per_image, rem / s.tiles_w * 4, rem % s.tiles_w * 4};
}

// The tiles of a panel as segments for the transforms: runs of at most L consecutive tiles
// of one tile row.
struct Segment {
  int64_t first = 0;  // index in the panel
  int n = 0;
  TilePos pos;
};
int panel_segments(const WinogradState& s, int64_t panel_t0, int64_t panel_tiles, Segment* out) {
  int count = 0;
  for (int64_t i = 0; i < panel_tiles;) {
    const TilePos pos = tile_pos(s, panel_t0 + i);
    const int64_t n = std::min({static_cast<int64_t>(s.tf->lanes), panel_tiles - i, s.tiles_w - pos.ox / 4});
    out[count++] = {i, static_cast<int>(n), pos};
    i += n;
  }
  return count;
}

// Input transform task: channel c of panel q (NR tiles from panel_t0) into V, and zeros in
// the panel's columns past the last tile.
void run_input_task(const WinogradState& s, const float* x, float* v, int64_t panel_t0, int64_t q, int64_t c) {
  const SgemmPlan& plan = s.plan;
  const int64_t nr = plan.kernel().nr, kc = plan.kernel().kc;
  const int64_t panel_tiles = std::min(nr, s.tiles - panel_t0);
  float* v_row = v + plan.b_block_offset(q, c / kc) + c % kc * nr;
  Segment segments[kMaxNr];
  const int count = panel_segments(s, panel_t0, panel_tiles, segments);
  gemm::WinogradInputSegment in;
  in.in_h = s.in_h, in.in_w = s.in_w, in.point_stride = s.v_stride;
  for (int i = 0; i < count; ++i) {
    const Segment& seg = segments[i];
    in.plane = x + (seg.pos.image * s.channels + c) * s.in_h * s.in_w;
    in.y0 = seg.pos.oy - s.pad_top, in.x0 = seg.pos.ox - s.pad_left;
    in.n = seg.n;
    in.v = v_row + seg.first;
    s.tf->input(in);
  }
  if (panel_tiles < nr) {  // keeps stale scratch (NaN, denormals) out of the GEMM's arithmetic
    for (int64_t p = 0; p < kPoints; ++p) {
      std::fill(v_row + p * s.v_stride + panel_tiles, v_row + p * s.v_stride + nr, 0.0f);
    }
  }
}

// GEMM task (chunk of filters, panel q of the block): M[p] for the 36 points, then the
// output transform and epilogue of its filters x tiles.
void run_gemm_task(const WinogradState& s, const RunContext& ctx, const float* v, float* m, int64_t panel_t0,
                   int64_t chunk, int64_t q) {
  const SgemmPlan& plan = s.plan;
  const gemm::SgemmMicroKernelInfo& uk = plan.kernel();
  const int64_t mr = uk.mr, nr = uk.nr;
  const int64_t k0 = chunk * s.chunk_rows, rows = std::min(s.chunk_rows, s.filters - k0);
  for (int64_t p = 0; p < kPoints; ++p) {
    const float* a = s.packed_u.data() + p * s.u_stride;
    const float* b = v + p * s.v_stride;
    float* c = m + p * s.m_point_stride;
    for (int64_t kb = 0; kb < plan.k_blocks(); ++kb) {
      gemm::SgemmTileArgs args;
      args.accumulate = kb > 0;
      const float* b_block = b + plan.b_block_offset(q, kb);
      const size_t kc = static_cast<size_t>(plan.block_k(kb));
      for (int64_t r = 0; r < rows; r += mr) {
        const float* a_block = a + plan.a_block_offset((k0 + r) / mr, kb);
        // U's panels are read once per tile panel, too far apart to stay in cache: fetch the
        // next one, which follows this one, while this one is multiplied.
        args.prefetch = a_block + mr * kc;
        args.prefetch_lines = mr * kc / gemm::kFloatsPerLine;
        uk.run(kc, a_block, b_block, c + r * nr, static_cast<size_t>(nr),
               static_cast<size_t>(std::min(mr, rows - r)), static_cast<size_t>(nr), args);
      }
    }
  }

  Segment segments[kMaxNr];
  const int count = panel_segments(s, panel_t0, std::min(nr, s.tiles - panel_t0), segments);
  const float* bias = s.has_bias ? ctx.inputs[2].as<const float>() : nullptr;
  const float* residual = s.has_residual ? ctx.inputs[3].as<const float>() : nullptr;
  float* y = ctx.outputs[0].as<float>();
  const int64_t out_plane = s.out_h * s.out_w;
  gemm::WinogradOutputSegment out;
  out.point_stride = s.m_point_stride;
  out.out_w = s.out_w;
  out.relu = s.relu;
  for (int64_t kk = 0; kk < rows; ++kk) {
    const int64_t k = k0 + kk;
    out.bias = bias ? bias[k] : 0.0f;
    for (int i = 0; i < count; ++i) {
      const Segment& seg = segments[i];
      const int64_t at = (seg.pos.image * s.filters + k) * out_plane + seg.pos.oy * s.out_w + seg.pos.ox;
      out.m = m + kk * nr + seg.first;
      out.n = seg.n;
      out.y = y + at;
      out.residual = residual ? residual + at : nullptr;
      out.rows = static_cast<int>(std::min<int64_t>(4, s.out_h - seg.pos.oy));
      out.cols = static_cast<int>(std::min<int64_t>(4 * seg.n, s.out_w - seg.pos.ox));
      s.tf->output(out);
    }
  }
}

void run_winograd(const RunContext& ctx) {
  const auto& s = ctx.state_as<WinogradState>();
  const int64_t nr = s.plan.kernel().nr;
  const float* x = ctx.inputs[0].as<const float>();
  float* v = static_cast<float*>(ctx.scratch);
  float* m = v + kPoints * s.v_stride;
  const double work = static_cast<double>(s.tiles) * s.channels * s.filters * kPoints;
  const int team = work < 64.0 * 64.0 * 64.0 ? 1 : ctx.threads;
  // One cost per panel (its GEMMs grow with the padded panel width and the channels, its
  // output transform with its tiles), for every split below.
  auto panel_cost = [&](int64_t t0) { return static_cast<double>(nr * s.channels + 8 * std::min(nr, s.tiles - t0)); };
  const int64_t all_panels = gemm::ceil_div(s.tiles, nr);
  if (team <= s.block_panels && (all_panels % team == 0 || all_panels >= 2 * team)) {
    // Whole panels, each runner starting on a contiguous run of the layer's, each panel
    // through V's panel slot and M areas of its runner's slot.
    parallel_for_balanced(
        team, all_panels, [&](int64_t q) { return panel_cost(q * nr); },
        [&](int64_t q, int slot) {
          float* m_own = m + static_cast<size_t>(slot * s.chunks) * s.m_task_floats;
          for (int64_t c = 0; c < s.channels; ++c) run_input_task(s, x, v, q * nr, slot, c);
          for (int64_t chunk = 0; chunk < s.chunks; ++chunk) {
            run_gemm_task(s, ctx, v, m_own + static_cast<size_t>(chunk) * s.m_task_floats, q * nr, chunk, slot);
          }
        });
    return;
  }
  for (int64_t block = 0; block < s.blocks; ++block) {
    const int64_t block_t0 = block * s.block_panels * nr;
    const int64_t panels = std::min(s.block_panels, gemm::ceil_div(s.tiles - block_t0, nr));
    auto block_panel_cost = [&](int64_t q) { return panel_cost(block_t0 + q * nr); };
    // Few panels: each step is one loop over the block's, its shares cut at the same panels
    // so that a runner multiplies the panels it transformed (keeping V local matters more
    // than balancing the smaller input transform by tiles).
    // 1. Input transform, (panel, channel) tasks.
    parallel_for_balanced(
        team, panels * s.channels, [&](int64_t task) { return block_panel_cost(task / s.channels); },
        [&](int64_t task) {
          const int64_t q = task / s.channels;
          run_input_task(s, x, v, block_t0 + q * nr, q, task % s.channels);
        });
    // 2. GEMMs and output transform, (panel, chunk) tasks; the next block's input transform
    //    starts after they have all returned, so it never overwrites V in use.
    parallel_for_balanced(
        team, panels * s.chunks,
        [&](int64_t task) {
          const int64_t rows = std::min(s.chunk_rows, s.filters - task % s.chunks * s.chunk_rows);
          return static_cast<double>(rows) * block_panel_cost(task / s.chunks);
        },
        [&](int64_t task) {
          const int64_t chunk = task % s.chunks, q = task / s.chunks;
          run_gemm_task(s, ctx, v, m + static_cast<size_t>(task) * s.m_task_floats, block_t0 + q * nr, chunk, q);
        });
  }
}

constexpr int kWinogradPriority = 15;  // above im2col (10); 1x1 (20) never takes a 3x3

#define OMNI_CONV_WINOGRAD_KERNELS(suffix, isa)                                                   \
  OMNI_REGISTER_KERNEL(conv_winograd_##suffix, {.op = "Conv",                                     \
                                                .name = "conv_f32_winograd_f43_" #suffix,         \
                                                .priority = kWinogradPriority,                    \
                                                .prepare = prepare_winograd<isa>,                 \
                                                .run = run_winograd,                              \
                                                .supports = supports_winograd<isa>});             \
  OMNI_REGISTER_KERNEL(fused_conv_winograd_##suffix, {.op = "FusedConv",                          \
                                                      .name = "fused_conv_f32_winograd_f43_" #suffix, \
                                                      .priority = kWinogradPriority,              \
                                                      .prepare = prepare_winograd<isa>,           \
                                                      .run = run_winograd,                        \
                                                      .supports = supports_winograd<isa>})

#if defined(__x86_64__)
OMNI_CONV_WINOGRAD_KERNELS(avx2, Isa::kAvx2);
OMNI_CONV_WINOGRAD_KERNELS(avx512, Isa::kAvx512);
#endif
#if defined(__aarch64__)
OMNI_CONV_WINOGRAD_KERNELS(neon, Isa::kNeon);
#endif

}  // namespace
}  // namespace omni::kernels
