// vild/background_task.h: one piece of work at a time on a second thread, waited for on the
// caller's thread (the training loops' asynchronous evaluation, vild/train_loop.h and
// vild/supervised_loop.h).
#pragma once

#include <exception>
#include <functional>
#include <thread>

namespace vild {

class BackgroundTask {
 public:
  BackgroundTask() = default;
  BackgroundTask(const BackgroundTask&) = delete;
  BackgroundTask& operator=(const BackgroundTask&) = delete;
  /// waits for unfinished work (an exception it threw is dropped: the owner is going away)
  ~BackgroundTask();

  /// waits for the previous work (rethrowing its exception), then runs `work` on a new thread
  /// (on_thread; with the caller's torch intra-op thread count) or right here (its exception
  /// then propagates at once)
  void run(std::function<void()> work, bool on_thread);
  /// waits for the work started last, if any; rethrows the exception it threw
  void wait();

 private:
  std::thread worker_;
  std::exception_ptr error_;
};

}  // namespace vild
