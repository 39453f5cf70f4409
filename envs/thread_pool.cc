#include "envs/thread_pool.h"

#include <stdexcept>
#include <string>

namespace vild::envs {

namespace {
// spin this many times on the generation counter before sleeping on the condition variable:
// batches arrive every few microseconds in training loops, so a short spin avoids the wake-up cost
constexpr int kSpinIterations = 4000;
}  // namespace

ThreadPool::ThreadPool(int num_threads) : num_threads_(num_threads) {
  if (num_threads < 1)
    throw std::invalid_argument("ThreadPool: num_threads must be >= 1, got " +
                                std::to_string(num_threads) + " (set --threads)");
  errors_.resize(num_threads);
  for (int w = 1; w < num_threads; ++w) workers_.emplace_back([this, w] { worker_loop(w); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
    fast_generation_.fetch_add(1, std::memory_order_release);
  }
  start_cv_.notify_all();
  for (auto& t : workers_) t.join();
}

void ThreadPool::run_share(int worker) {
  try {
    for (int t = worker; t < num_tasks_; t += num_threads_) (*fn_)(t);
  } catch (...) {
    errors_[worker] = std::current_exception();
  }
}

void ThreadPool::worker_loop(int worker) {
  uint64_t seen = 0;
  for (;;) {
    // wait for a new generation: spin first, then sleep
    bool got = false;
    for (int i = 0; i < kSpinIterations; ++i) {
      if (fast_generation_.load(std::memory_order_acquire) != seen) {
        got = true;
        break;
      }
#if defined(__x86_64__) || defined(__i386__)
      __builtin_ia32_pause();
#endif
    }
    if (!got) {
      std::unique_lock<std::mutex> lock(mutex_);
      start_cv_.wait(lock, [&] { return stop_ || generation_ != seen; });
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stop_) return;
      seen = generation_;
    }
    run_share(worker);
    if (fast_pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
      std::lock_guard<std::mutex> lock(mutex_);
      done_cv_.notify_one();
    }
  }
}

void ThreadPool::run(int num_tasks, const std::function<void(int)>& fn) {
  if (num_tasks <= 0) return;
  fn_ = &fn;
  num_tasks_ = num_tasks;
  for (auto& e : errors_) e = nullptr;
  const int helpers = std::min(num_threads_, num_tasks) - 1;
  if (num_threads_ > 1) {
    fast_pending_.store(num_threads_ - 1, std::memory_order_release);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++generation_;
      fast_generation_.store(generation_, std::memory_order_release);
    }
    start_cv_.notify_all();
  }
  (void)helpers;
  run_share(0);
  if (num_threads_ > 1) {
    // wait for the workers: spin, then sleep
    bool done = false;
    for (int i = 0; i < kSpinIterations; ++i) {
      if (fast_pending_.load(std::memory_order_acquire) == 0) {
        done = true;
        break;
      }
#if defined(__x86_64__) || defined(__i386__)
      __builtin_ia32_pause();
#endif
    }
    if (!done) {
      std::unique_lock<std::mutex> lock(mutex_);
      done_cv_.wait(lock, [&] { return fast_pending_.load(std::memory_order_acquire) == 0; });
    }
  }
  fn_ = nullptr;
  for (auto& e : errors_)
    if (e) std::rethrow_exception(e);
}

}  // namespace vild::envs
