// envs/thread_pool.h: a fixed pool of worker threads that runs one parallel loop at a time.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace vild::envs {

/// Runs fn(task) for task = 0..num_tasks-1 on up to `num_threads` threads (the caller is one of
/// them). Tasks are claimed dynamically from a shared counter, so a worker that the OS has not
/// scheduled (an oversubscribed machine: another busy process per core) holds nothing up: the
/// caller runs every task nobody has claimed. Work that depends only on the task index therefore
/// gives identical results whatever the thread count and whoever runs it. Idle workers and the
/// waiting caller spin briefly, then sleep on a condition variable. A claimed task can still be
/// held up when the OS preempts its thread mid-task (a timeslice is milliseconds), and tasks of a
/// fraction of a microsecond (Pendulum) cost more to hand over than to run: so the caller
/// measures, 32 runs each, the time per task on the threads and on the caller alone, keeps the
/// faster for 32, 64, ... up to 65536 runs (at most half a second) while it keeps winning, and
/// measures again (on the caller alone, the workers sleep and leave the cores to other
/// processes). The exception of the lowest failing task is rethrown on the caller's thread after every task has finished. Tasks
/// must not wait for each other (a 1-thread pool, or runs on the caller alone, never finish).
/// The workers run each run()'s tasks at the caller's scheduling policy (SCHED_OTHER, SCHED_IDLE,
/// ...; Linux): a pool stepped by a thread at SCHED_IDLE (the asynchronous evaluation beside the
/// training threads) takes only the cycles others leave idle, on all its threads, and all its
/// threads run at the normal priority again once the caller does.
class ThreadPool {
 public:
  explicit ThreadPool(int num_threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int num_threads() const { return num_threads_; }
  void run(int num_tasks, const std::function<void(int)>& fn);

 private:
  void worker_loop();
  /// claims and runs tasks of generation `gen` until none is left
  void run_tasks(uint32_t gen);
  /// every task on the caller, in order
  void run_serial(int num_tasks, const std::function<void(int)>& fn);
  /// the tasks claimed by the caller and the workers
  void run_parallel(int num_tasks, const std::function<void(int)>& fn);
  /// from one measurement (or exploitation) phase to the next
  void next_phase();

  int num_threads_;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_cv_, done_cv_;
  bool stop_ = false;
  // generation | task count | next unclaimed task (thread_pool.cc): a claim succeeds only on
  // an unclaimed task of its own generation
  std::atomic<uint64_t> ticket_{0};
  std::atomic<int> done_{0};  // tasks finished in the current generation
  std::atomic<const std::function<void(int)>*> fn_{nullptr};
  std::atomic<bool> caller_sleeping_{false};
  std::atomic<int> policy_;  // the caller's scheduling policy at its last parallel run
  int error_task_ = -1;  // under mutex_
  // the caller's alone (run() is called from one thread at a time): which way runs are going
  enum class Phase { kMeasureThreads, kMeasureCaller, kExploit };
  Phase phase_ = Phase::kMeasureThreads;
  bool serial_ = false;             // runs go on the caller alone
  bool serial_won_ = false;         // the last measurement's winner
  int epoch_runs_ = 0;              // runs of the current measurement
  int64_t epoch_ns_ = 0;            // their wall time
  int64_t epoch_tasks_ = 0;         // and tasks
  double ns_per_task_[2] = {0, 0};  // last measured: on the threads, on the caller alone
  int exploit_epochs_ = 1;          // length of the current exploitation, in measurement epochs
  int exploit_left_ = 0;            // runs left in it
  int64_t exploit_start_ns_ = 0;    // when it began (steady clock)
  std::exception_ptr error_;
};

}  // namespace vild::envs
