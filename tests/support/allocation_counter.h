// Counts every heap allocation of the process (malloc, calloc, realloc, aligned_alloc,
// posix_memalign, operator new) made while counting is on. Link allocation_counter.cpp only
// into the test binaries that use it: it replaces the allocation functions.
#pragma once

namespace omni::testing {

// Runs `f` and returns how many allocations happened meanwhile.
template <typename F>
long count_allocations(F&& f);

void start_counting_allocations();
long stop_counting_allocations();  // the count since start

template <typename F>
long count_allocations(F&& f) {
  start_counting_allocations();
  f();
  return stop_counting_allocations();
}

}  // namespace omni::testing
