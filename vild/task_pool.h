// vild/task_pool.h: the caller's thread plus a few workers sharing the pieces of one update
// (TRPO's value regression beside its policy step, the halves of a Fisher product, SAC's two
// critics). Whoever gets to a task first runs it: a caller that waits for a task nobody has
// started runs it itself (and one whose task runs elsewhere runs other queued tasks meanwhile),
// so with no workers everything runs inline, in submission order of the waits, and the results
// never depend on how many threads there are. Idle workers and waiting
// callers spin for a fraction of a millisecond before they sleep: one update's tasks follow each
// other closely, and waking a sleeping thread is slow next to them; while other work of the
// process runs beside the pool (BackgroundScope) they spin a tenth of that (docs/training.md).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace vild {

class TaskPool {
 public:
  struct Task;
  using Handle = std::shared_ptr<Task>;

  /// while one is alive (anywhere in the process), idle workers and waiting callers of every
  /// pool spin only briefly before they sleep, leaving the cycles to the thread that holds it
  /// (BackgroundTask's work: the asynchronous evaluation)
  class BackgroundScope {
   public:
    BackgroundScope();
    ~BackgroundScope();
    BackgroundScope(const BackgroundScope&) = delete;
    BackgroundScope& operator=(const BackgroundScope&) = delete;
  };
  /// how long an idle worker or a waiting caller spins before it sleeps: 300 us, 30 us while a
  /// BackgroundScope is alive
  static std::chrono::microseconds spin_time();

  /// `threads` counts the caller: 1 (or less) = no workers, everything runs inside wait().
  /// Workers use the creating thread's torch intra-op thread count (a new thread would otherwise
  /// start with OpenMP's default, all cores, and fight the caller for them).
  explicit TaskPool(int threads = 1);
  TaskPool(const TaskPool&) = delete;
  TaskPool& operator=(const TaskPool&) = delete;
  /// finishes nothing: tasks not yet started are dropped, running ones are joined
  ~TaskPool();

  /// the caller plus the workers
  int threads() const { return static_cast<int>(workers_.size()) + 1; }

  /// queues `fn` for a worker (or for the caller's wait(), whichever comes first)
  Handle submit(std::function<void()> fn);
  /// the same, ahead of the tasks already queued: for a task the caller will wait for soon,
  /// while earlier ones may wait (VILD's gradient penalty before SAC's prepared passes)
  Handle submit_first(std::function<void()> fn);
  /// returns when the task has run: runs it here if no worker has started it, else runs other
  /// queued tasks (such as the ones that task submits) until it ends, then blocks; rethrows the
  /// exception it threw
  void wait(const Handle& task);
  /// drops the task if nobody has started it (true: it will never run), else waits for it to
  /// end and returns false (its exception is dropped): for leaving a scope early
  bool cancel(const Handle& task);
  /// waits for tasks[0..count) in order, each as wait() does, even when one throws; then
  /// rethrows the first exception (for tasks whose work writes into memory the caller frees next)
  void wait_all(const Handle* tasks, size_t count);
  void wait_all(const std::vector<Handle>& tasks) { wait_all(tasks.data(), tasks.size()); }
  /// runs fns[1..] as tasks and fns[0] here, then waits for all (in order); rethrows the first
  /// exception after every task has ended
  void run(const std::vector<std::function<void()>>& fns);

 private:
  void worker_loop();
  Handle enqueue(std::function<void()> fn, bool first);
  Handle try_pop();  // the queue's first task, or null
  static bool claim(Task& task);
  void finish(Task& task);

  std::mutex mutex_;
  std::condition_variable work_cv_, done_cv_;
  std::deque<Handle> queue_;
  std::atomic<int> queued_{0};     // queue_.size(), readable without the lock (spinning)
  std::atomic<bool> stop_{false};  // set under the lock, read while spinning too
  int intra_op_threads_ = 1;
  std::vector<std::thread> workers_;
};

struct TaskPool::Task {
  std::function<void()> fn;
  std::atomic<int> state{0};  // 0 queued, 1 running, 2 done
  std::exception_ptr error;
};

}  // namespace vild
