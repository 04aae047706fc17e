// parallel_for.cpp - a shared atomic cursor over the indices; the calling thread works too.
#include "parallel_for.hpp"

#include <sched.h>

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

namespace hgp {

void parallel_for(size_t count, int threads, const std::function<void(size_t, int)>& body) {
  const int n_threads = int(std::max<size_t>(1, std::min<size_t>(size_t(std::max(threads, 1)), count)));
  std::atomic<size_t> next{0};
  auto run = [&](int thread) {
    for (size_t index; (index = next.fetch_add(1)) < count;) body(index, thread);
  };
  std::vector<std::thread> pool;
  pool.reserve(size_t(n_threads - 1));
  for (int t = 1; t < n_threads; ++t) pool.emplace_back(run, t);
  run(0);
  for (std::thread& t : pool) t.join();
}

int available_cores() {
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof(set), &set) == 0) return std::max(1, CPU_COUNT(&set));
  return int(std::max(1u, std::thread::hardware_concurrency()));
}

}  // namespace hgp
