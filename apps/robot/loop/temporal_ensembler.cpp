#include "loop/temporal_ensembler.h"

#include <cmath>

#include "omni/error.h"

namespace omni::robot {

TemporalEnsembler::TemporalEnsembler(std::size_t chunk_size, std::size_t action_dim, double k)
    : chunk_size_(chunk_size),
      action_dim_(action_dim),
      k_(k),
      actions_(chunk_size * chunk_size * action_dim),
      starts_(chunk_size, 0) {
  check(chunk_size > 0 && action_dim > 0, "temporal ensembler: chunk size and action dim must be positive");
  check(std::isfinite(k) && k >= 0, "temporal ensembler: k must be a finite number >= 0");
}

bool TemporalEnsembler::add(std::int64_t start, std::span<const float> chunk) {
  // (On the loop's path: no check() here, its message string would allocate on every call.)
  if (chunk.size() != chunk_size_ * action_dim_) throw Error("temporal ensembler: a chunk has the wrong size");
  if (count_ > 0 && start <= starts_[(oldest_ + count_ - 1) % chunk_size_]) return false;
  std::size_t slot;
  if (count_ < chunk_size_) {
    slot = (oldest_ + count_) % chunk_size_;
    ++count_;
  } else {
    slot = oldest_;  // the oldest chunk covers fewer future steps than any other
    oldest_ = (oldest_ + 1) % chunk_size_;
  }
  starts_[slot] = start;
  const std::size_t stride = chunk_size_ * action_dim_;
  for (std::size_t i = 0; i < stride; ++i) actions_[slot * stride + i] = chunk[i];
  return true;
}

bool TemporalEnsembler::action_at(std::int64_t step, std::span<double> out) const {
  if (out.size() != action_dim_) throw Error("temporal ensembler: output has the wrong size");
  const std::size_t stride = chunk_size_ * action_dim_;
  double weight_sum = 0;
  std::size_t order = 0;  // i of exp(-k i): 0 for the oldest covering chunk
  // Slots from the oldest chunk to the newest: the weights follow prediction age.
  for (std::size_t n = 0; n < count_; ++n) {
    const std::size_t slot = (oldest_ + n) % chunk_size_;
    const std::int64_t offset = step - starts_[slot];
    if (offset < 0 || offset >= static_cast<std::int64_t>(chunk_size_)) continue;
    const double w = std::exp(-k_ * static_cast<double>(order));
    const float* a = &actions_[slot * stride + static_cast<std::size_t>(offset) * action_dim_];
    if (order == 0) {
      for (std::size_t d = 0; d < action_dim_; ++d) out[d] = 0;
    }
    for (std::size_t d = 0; d < action_dim_; ++d) out[d] += w * static_cast<double>(a[d]);
    weight_sum += w;
    ++order;
  }
  if (order == 0) return false;
  for (std::size_t d = 0; d < action_dim_; ++d) out[d] /= weight_sum;
  return true;
}

std::size_t TemporalEnsembler::coverage(std::int64_t step) const {
  std::size_t covering = 0;
  for (std::size_t n = 0; n < count_; ++n) {
    const std::int64_t offset = step - starts_[(oldest_ + n) % chunk_size_];
    if (offset >= 0 && offset < static_cast<std::int64_t>(chunk_size_)) ++covering;
  }
  return covering;
}

void TemporalEnsembler::clear() {
  count_ = 0;
  oldest_ = 0;
}

}  // namespace omni::robot
