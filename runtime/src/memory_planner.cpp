#include "memory_planner.h"

#include <algorithm>
#include <numeric>

namespace omni::runtime {

MemoryPlan plan_memory(std::span<const BufferRequest> requests, size_t alignment) {
  auto aligned = [&](size_t n) { return (n + alignment - 1) / alignment * alignment; };
  std::vector<size_t> order(requests.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    if (requests[a].bytes != requests[b].bytes) return requests[a].bytes > requests[b].bytes;
    return requests[a].first_step < requests[b].first_step;
  });

  MemoryPlan plan;
  plan.offsets.assign(requests.size(), 0);
  std::vector<size_t> placed;  // request indices, in placement order
  std::vector<std::pair<size_t, size_t>> busy;  // [begin, end) of placed buffers alive with this one
  for (size_t r : order) {
    const BufferRequest& req = requests[r];
    const size_t size = aligned(req.bytes);
    busy.clear();
    for (size_t p : placed) {
      const BufferRequest& other = requests[p];
      const bool overlaps_in_time = other.first_step <= req.last_step && req.first_step <= other.last_step;
      if (overlaps_in_time) busy.emplace_back(plan.offsets[p], plan.offsets[p] + aligned(other.bytes));
    }
    std::sort(busy.begin(), busy.end());
    size_t offset = 0;
    for (const auto& [begin, end] : busy) {
      if (offset + size <= begin) break;  // the gap before this buffer fits
      offset = std::max(offset, end);
    }
    plan.offsets[r] = offset;
    plan.arena_bytes = std::max(plan.arena_bytes, offset + size);
    placed.push_back(r);
  }
  return plan;
}

}  // namespace omni::runtime
