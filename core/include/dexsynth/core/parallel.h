#pragma once
// tbb::parallel_for over [begin, end) with its hand-offs made visible to ThreadSanitizer.
//
// TBB already orders a task's writes before the caller's reads after the loop (and the caller's writes
// before the tasks), but through its own futex-based waits: Debian's libtbb is not instrumented, so TSan
// sees a worker write a result and the caller read it with no synchronisation between them, and reports a
// race (docs/RELIABILITY.md, "Sanitizers"). Here every chunk starts with an acquire and ends with a release
// on one atomic counter that the caller released before the loop and acquires after it: the same order
// TBB gives, in a form TSan understands. The cost is two atomic operations per chunk.
//
// Include it only where TBB::tbb is linked (every module that runs loops in parallel links it).

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>

namespace dexsynth {

// body(const tbb::blocked_range<Index>&) for chunks that TBB's auto-partitioner chooses (a chunk may hold
// one index: give each chunk its own scratch space, not each index).
template <class Index, class RangeBody>
void parallel_for_chunks(Index begin, Index end, const RangeBody& body) {
  std::atomic<unsigned> hand_off{0};
  hand_off.store(0, std::memory_order_release);
  tbb::parallel_for(tbb::blocked_range<Index>(begin, end), [&](const tbb::blocked_range<Index>& range) {
    (void)hand_off.load(std::memory_order_acquire);
    body(range);
    hand_off.fetch_add(1, std::memory_order_release);
  });
  (void)hand_off.load(std::memory_order_acquire);
}

// body(Index i) for every i in [begin, end).
template <class Index, class Body>
void parallel_for_each_index(Index begin, Index end, const Body& body) {
  parallel_for_chunks(begin, end, [&](const tbb::blocked_range<Index>& range) {
    for (Index i = range.begin(); i != range.end(); ++i) body(i);
  });
}

}  // namespace dexsynth
