// parallel_for.hpp - the trainer's one thread pool: body(index, thread) for every index in
// [0, count) on up to `threads` threads (the caller's among them), each index once, taken in
// order by whichever thread is free. Results must depend on the index only, never on the
// thread, so a fit is the same on any number of cores; `thread` (< threads) selects scratch.
#pragma once

#include <cstddef>
#include <functional>

namespace hgp {

void parallel_for(size_t count, int threads, const std::function<void(size_t index, int thread)>& body);

// The default --threads: the cores this process may use (at least 1).
int available_cores();

}  // namespace hgp
