// Assigns every buffer an offset in one arena so that buffers alive at the same time never
// overlap (TFLite's greedy-by-size strategy): the biggest buffers are placed first, each at
// the lowest aligned offset that does not overlap a placed buffer with an intersecting
// lifetime. Deterministic for the same requests.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace omni::runtime {

struct BufferRequest {
  size_t bytes = 0;
  size_t first_step = 0;  // alive from this step ...
  size_t last_step = 0;   // ... through this one, inclusive
};

struct MemoryPlan {
  std::vector<size_t> offsets;  // one per request, multiples of the alignment
  size_t arena_bytes = 0;
};

MemoryPlan plan_memory(std::span<const BufferRequest> requests, size_t alignment = 64);

}  // namespace omni::runtime
