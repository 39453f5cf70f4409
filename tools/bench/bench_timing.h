// tools/bench/bench_timing.h: timing one call of a benchmark (torch-free header).
//
// Wall-clock median and minimum, plus the median CPU time of the calling thread: on a loaded
// machine the wall time includes the time the thread waited for a core, its CPU time does not
// (one intra-op thread: the work runs on the calling thread).
#pragma once

#include <time.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <vector>

namespace vild::bench {

struct Timing {
  double median_ms = 0, min_ms = 0;  // wall clock
  double cpu_ms = 0;                 // median thread CPU time (robust to a loaded machine)
};

inline double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

/// runs fn `warmup` times, then `reps` timed times
inline Timing time_it(const std::function<void()>& fn, int warmup, int reps) {
  for (int i = 0; i < warmup; ++i) fn();
  std::vector<double> ms, cpu;
  for (int i = 0; i < reps; ++i) {
    const double c0 = thread_cpu_ms();
    const auto t0 = std::chrono::steady_clock::now();
    fn();
    const auto t1 = std::chrono::steady_clock::now();
    cpu.push_back(thread_cpu_ms() - c0);
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  std::sort(cpu.begin(), cpu.end());
  return {ms[ms.size() / 2], ms.front(), cpu[cpu.size() / 2]};
}

}  // namespace vild::bench
