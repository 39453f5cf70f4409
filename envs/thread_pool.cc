#include "envs/thread_pool.h"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <string>

namespace vild::envs {

namespace {
// spin this many times before sleeping on the condition variable: batches arrive every few
// microseconds in training loops, so a short spin avoids the wake-up cost; on an oversubscribed
// machine the sleep (and the dynamic claiming) keeps a descheduled thread from stalling the rest
constexpr int kSpinIterations = 4000;

// the caller measures both ways of running (kEpochRuns runs each: on the threads, then on the
// caller alone) and keeps the faster for 1, 2, 4 ... kMaxExploitEpochs epochs while it keeps
// winning, but at most kMaxExploitNs, then measures again. The long exploitation keeps the
// measurement of the losing way cheap where runs are short (Pendulum: 32 runs on the threads
// cost as much as ~300 on the caller, and 2048 exploited runs made 2 threads 17% slower than 1);
// the time cap keeps the pool adapting within half a second where runs are long.
constexpr int kEpochRuns = 32;
constexpr int kMaxExploitEpochs = 2048;
constexpr int64_t kMaxExploitNs = 500'000'000;

inline int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

// the ticket: generation (24 bits) | task count (20 bits) | next unclaimed task (20 bits); the
// count travels with the claim, so a claim can only succeed on a task of its own generation
constexpr int kIndexBits = 20;
constexpr uint64_t kIndexMask = (uint64_t{1} << kIndexBits) - 1;
constexpr int kMaxTasksPerTicket = static_cast<int>(kIndexMask);
inline uint32_t gen_of(uint64_t t) { return static_cast<uint32_t>(t >> (2 * kIndexBits)); }
inline int count_of(uint64_t t) { return static_cast<int>((t >> kIndexBits) & kIndexMask); }
inline int index_of(uint64_t t) { return static_cast<int>(t & kIndexMask); }
inline uint64_t make_ticket(uint32_t gen, int count) {
  return (static_cast<uint64_t>(gen & 0xffffffu) << (2 * kIndexBits)) |
         (static_cast<uint64_t>(count) << kIndexBits);
}
}  // namespace

ThreadPool::ThreadPool(int num_threads)
    : num_threads_(num_threads), policy_(sched_getscheduler(0)) {
  if (num_threads < 1)
    throw std::invalid_argument("ThreadPool: num_threads must be >= 1, got " +
                                std::to_string(num_threads) + " (set --threads)");
  for (int w = 1; w < num_threads; ++w) workers_.emplace_back([this] { worker_loop(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  start_cv_.notify_all();
  for (auto& t : workers_) t.join();
}

void ThreadPool::run_tasks(uint32_t gen) {
  for (;;) {
    uint64_t t = ticket_.load(std::memory_order_acquire);
    if (gen_of(t) != gen) return;
    const int n = count_of(t);
    if (index_of(t) >= n) return;
    if (!ticket_.compare_exchange_weak(t, t + 1, std::memory_order_acq_rel)) continue;
    // task index_of(t) of this generation is ours and unfinished, so the caller is still inside
    // this run() and fn_ is this generation's
    const int task = index_of(t);
    const std::function<void(int)>* fn = fn_.load(std::memory_order_relaxed);
    try {
      (*fn)(task);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (error_task_ < 0 || task < error_task_) {
        error_task_ = task;
        error_ = std::current_exception();
      }
    }
    // seq_cst with the caller's store of caller_sleeping_ and its load of done_: one of the two
    // sees the other, so the last task's end is never missed
    if (done_.fetch_add(1) + 1 == n && caller_sleeping_.load()) {
      std::lock_guard<std::mutex> lock(mutex_);
      done_cv_.notify_one();
    }
  }
}

void ThreadPool::worker_loop() {
  // generation 0 is the constructor's: a worker that starts after the first run() was published
  // must still take part in it
  uint32_t seen = 0;
  int policy = sched_getscheduler(0);  // this worker's, inherited from the constructing thread
  for (;;) {
    // wait for a new generation: spin first, then sleep
    bool got = false;
    for (int i = 0; i < kSpinIterations; ++i) {
      if (gen_of(ticket_.load(std::memory_order_acquire)) != seen) {
        got = true;
        break;
      }
      cpu_relax();
    }
    if (!got) {
      std::unique_lock<std::mutex> lock(mutex_);
      start_cv_.wait(lock, [&] { return stop_ || gen_of(ticket_.load()) != seen; });
      if (stop_) return;
    } else {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stop_) return;
    }
    seen = gen_of(ticket_.load(std::memory_order_acquire));
    // the caller's policy, stored before the generation was published
    const int want = policy_.load(std::memory_order_relaxed);
    if (want >= 0 && want != policy) {
      sched_param param{};
      // (back up from SCHED_IDLE needs CAP_SYS_NICE or RLIMIT_NICE, as the caller's raise did;
      // when refused the worker stays as it is until the caller's policy changes again)
      pthread_setschedparam(pthread_self(), want, &param);
      policy = want;
    }
    run_tasks(seen);
  }
}

void ThreadPool::run_serial(int num_tasks, const std::function<void(int)>& fn) {
  std::exception_ptr first;
  for (int t = 0; t < num_tasks; ++t) {
    try {
      fn(t);
    } catch (...) {
      if (!first) first = std::current_exception();
    }
  }
  if (first) std::rethrow_exception(first);
}

void ThreadPool::next_phase() {
  epoch_runs_ = 0;
  epoch_ns_ = 0;
  epoch_tasks_ = 0;
  switch (phase_) {
    case Phase::kMeasureThreads:
      phase_ = Phase::kMeasureCaller;
      serial_ = true;
      break;
    case Phase::kMeasureCaller: {
      const bool caller_wins = ns_per_task_[1] < ns_per_task_[0];
      exploit_epochs_ =
          caller_wins == serial_won_ ? std::min(2 * exploit_epochs_, kMaxExploitEpochs) : 1;
      serial_won_ = caller_wins;
      serial_ = caller_wins;
      phase_ = Phase::kExploit;
      exploit_left_ = exploit_epochs_ * kEpochRuns;
      exploit_start_ns_ = now_ns();
      break;
    }
    case Phase::kExploit:
      phase_ = Phase::kMeasureThreads;
      serial_ = false;
      break;
  }
}

void ThreadPool::run(int num_tasks, const std::function<void(int)>& fn) {
  if (num_tasks <= 0) return;
  if (num_threads_ == 1 || num_tasks == 1) {
    run_serial(num_tasks, fn);
    return;
  }
  using Clock = std::chrono::steady_clock;
  if (phase_ == Phase::kExploit) {
    // (the clock every 64 runs: a run can take less than a microsecond)
    if (--exploit_left_ <= 0 ||
        ((exploit_left_ & 63) == 0 && now_ns() - exploit_start_ns_ > kMaxExploitNs))
      next_phase();  // this run still goes the exploited way
    if (phase_ != Phase::kExploit ? serial_won_ : serial_) {
      run_serial(num_tasks, fn);
    } else {
      run_parallel(num_tasks, fn);
    }
    return;
  }
  const auto t0 = Clock::now();
  try {
    if (serial_) {
      run_serial(num_tasks, fn);
    } else {
      run_parallel(num_tasks, fn);
    }
  } catch (...) {
    next_phase();  // a failed run measures nothing
    throw;
  }
  epoch_ns_ += std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
  epoch_tasks_ += num_tasks;
  if (++epoch_runs_ == kEpochRuns) {
    ns_per_task_[serial_ ? 1 : 0] =
        static_cast<double>(epoch_ns_) / static_cast<double>(epoch_tasks_);
    next_phase();
  }
}

void ThreadPool::run_parallel(int num_tasks, const std::function<void(int)>& fn) {
  const uint32_t gen = (gen_of(ticket_.load(std::memory_order_relaxed)) + 1) & 0xffffffu;
  fn_.store(&fn, std::memory_order_relaxed);
  done_.store(0, std::memory_order_relaxed);
  error_task_ = -1;
  error_ = nullptr;
  policy_.store(sched_getscheduler(0), std::memory_order_relaxed);  // the workers follow it
  {
    // under the lock, so a worker cannot miss the change between its check and its wait (run()
    // sends 1-thread pools to run_serial)
    std::lock_guard<std::mutex> lock(mutex_);
    ticket_.store(make_ticket(gen, num_tasks), std::memory_order_release);
  }
  start_cv_.notify_all();
  run_tasks(gen);  // the caller takes whatever no worker has claimed
  if (done_.load(std::memory_order_acquire) != num_tasks) {
    // a worker is still inside a task: spin, then sleep
    bool finished = false;
    for (int i = 0; i < kSpinIterations; ++i) {
      if (done_.load(std::memory_order_acquire) == num_tasks) {
        finished = true;
        break;
      }
      cpu_relax();
    }
    if (!finished) {
      std::unique_lock<std::mutex> lock(mutex_);
      caller_sleeping_.store(true);
      done_cv_.wait(lock, [&] { return done_.load() == num_tasks; });
      caller_sleeping_.store(false, std::memory_order_relaxed);
    }
  }
  fn_.store(nullptr, std::memory_order_relaxed);
  std::exception_ptr e;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    e = error_;
    error_ = nullptr;
  }
  if (e) std::rethrow_exception(e);
}

}  // namespace vild::envs
