// Winograd F(4x4, 3x3) input and output transforms for aarch64 NEON: 4 tiles per Q vector
// (the templates of gemm/winograd_transform.h; the shuffles become uzp / zip / ext).
#include "gemm/winograd_transform.h"

namespace omni::kernels::gemm {
namespace {

// No lane masks on NEON: partial vectors (segment tails, image borders) go lane by lane.
struct Neon {
  static constexpr int kLanes = 4;
  using Vec = winograd_detail::Lanes<kLanes>::Vec;
  static Vec load_range(const float* p, int lo, int hi) {
    if (lo == 0 && hi == kLanes) return winograd_detail::Lanes<kLanes>::load(p);
    Vec v{};
    for (int i = lo; i < hi; ++i) v[i] = p[i];
    return v;
  }
  static void store_first(float* p, Vec v, int n) {
    for (int i = 0; i < n; ++i) p[i] = v[i];
  }
};

}  // namespace

extern const WinogradF43Transforms winograd_f43_neon{.isa = Isa::kNeon,
                                                     .lanes = Neon::kLanes,
                                                     .input = winograd_detail::input_segment<Neon>,
                                                     .output = winograd_detail::output_segment<Neon>};

}  // namespace omni::kernels::gemm
