// Which of a loop's tasks one thread starts on, when tasks of unequal cost are cut into
// contiguous runs of about equal cost (a cut by count gives one thread most of the work in a
// loop whose last panel holds 4 tiles of 32). parallel_for_balanced (parallel_for.h) uses it.
//
// Contiguous runs keep a thread on the data it produced in the loop before (writing cache
// lines another core holds is ~10x slower than writing one's own on the machines we measure).
// The split depends on the thread count; what a task computes must not, so outputs stay
// bitwise identical for any number of threads.
#pragma once

#include <algorithm>
#include <cstdint>
#include <utility>

namespace omni::kernels {

// Tasks [begin, end) of 0 ... count - 1 for `thread` of `threads`: task i goes to the thread
// whose equal share of the total cost holds the middle of task i's cost. Every task goes to
// exactly one thread; a thread may get none. cost(i) >= 0.
template <class Cost>
std::pair<int64_t, int64_t> balanced_share(int64_t count, int thread, int threads, Cost&& cost) {
  double total = 0.0;
  for (int64_t i = 0; i < count; ++i) total += cost(i);
  if (threads <= 1 || total <= 0.0) {
    return thread == 0 ? std::pair<int64_t, int64_t>{0, count} : std::pair<int64_t, int64_t>{count, count};
  }
  auto owner = [&](double middle) {
    const int t = static_cast<int>(middle / total * threads);
    return t < threads ? t : threads - 1;
  };
  int64_t begin = count, end = count;
  double before = 0.0;
  for (int64_t i = 0; i < count; ++i) {
    const double c = cost(i);
    const int t = owner(before + 0.5 * c);
    if (t >= thread && begin == count) begin = i;
    if (t > thread) {
      end = i;
      break;
    }
    before += c;
  }
  return {begin, std::max(begin, end)};
}

}  // namespace omni::kernels
