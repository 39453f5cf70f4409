// vild/background_task.h: one piece of work at a time on a second thread, waited for on the
// caller's thread (the training loops' asynchronous evaluation, vild/train_loop.h and
// vild/supervised_loop.h).
#pragma once

#include <exception>
#include <functional>
#include <mutex>
#include <thread>

namespace vild {

class BackgroundTask {
 public:
  /// how the second thread is scheduled against the caller's threads
  enum class Priority {
    kNormal,
    /// SCHED_IDLE while the caller goes on, normal again once the caller waits for it: the
    /// work runs on the cycles the caller's threads leave idle and takes no core from them
    /// while they can run (the asynchronous evaluation beside the training loop's update
    /// threads), yet is never starved by other processes once the caller needs it. Applied only
    /// where the process may raise the thread back (CAP_SYS_NICE, or RLIMIT_NICE >= 20);
    /// elsewhere the thread keeps the normal priority (idle_applied() says which)
    kIdle,
  };
  explicit BackgroundTask(Priority priority = Priority::kNormal) : priority_(priority) {}
  BackgroundTask(const BackgroundTask&) = delete;
  BackgroundTask& operator=(const BackgroundTask&) = delete;
  /// waits for unfinished work (an exception it threw is dropped: the owner is going away)
  ~BackgroundTask();

  /// waits for the previous work (rethrowing its exception), then runs `work` on a new thread
  /// (on_thread; with the caller's torch intra-op thread count and this task's priority) or
  /// right here (its exception then propagates at once; the caller's priority)
  void run(std::function<void()> work, bool on_thread);
  /// waits for the work started last, if any (a kIdle thread back at the normal priority first);
  /// rethrows the exception it threw
  void wait();
  /// true when the last thread started ran at SCHED_IDLE until wait() (kIdle only); valid
  /// after wait()
  bool idle_applied() const { return idle_applied_; }

 private:
  void join();  // raises a lowered thread, then joins it

  Priority priority_;
  std::mutex priority_mutex_;  // the thread's lowering against wait()'s raising
  bool idle_applied_ = false;
  bool raise_requested_ = false;
  std::thread worker_;
  std::exception_ptr error_;
};

}  // namespace vild
