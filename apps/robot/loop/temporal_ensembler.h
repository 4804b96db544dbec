// ACT's temporal ensembling (Zhao et al. 2023): every policy step predicts a chunk of T
// future actions, so step t is covered by up to T chunks. The action for step t is their
// weighted mean with weights exp(-k * i), i = 0 for the OLDEST prediction (ACT's choice:
// a small k trusts old and new predictions almost equally, a large k favours the oldest),
// normalized to sum to one.
//
//   smoothing:
//     ensemble_k: 0.01          # k above; 0 = plain mean
//
// The chunks live in a preallocated ring (one slot per chunk step, so no covering chunk is
// ever dropped when one chunk arrives per step); nothing allocates after construction.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace omni::robot {

class TemporalEnsembler {
 public:
  TemporalEnsembler(std::size_t chunk_size, std::size_t action_dim, double k);

  std::size_t chunk_size() const { return chunk_size_; }
  std::size_t action_dim() const { return action_dim_; }

  // A chunk predicted at policy step `start`: chunk[i * action_dim + d] is the action for step
  // start + i. Chunks must arrive with increasing `start`; a chunk whose start is not above
  // the newest one's is ignored (returns false).
  bool add(std::int64_t start, std::span<const float> chunk);

  // The ensembled action for `step` into out (action_dim values); false (out untouched) when
  // no stored chunk covers it.
  bool action_at(std::int64_t step, std::span<double> out) const;

  // How many stored chunks cover `step`.
  std::size_t coverage(std::int64_t step) const;

  void clear();

 private:
  std::size_t chunk_size_, action_dim_;
  double k_;
  std::vector<float> actions_;        // [chunk_size slots][chunk_size][action_dim]
  std::vector<std::int64_t> starts_;  // per slot
  std::size_t count_ = 0;             // filled slots
  std::size_t oldest_ = 0;            // slot of the oldest chunk
};

}  // namespace omni::robot
