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

  /// runs `work` on a new thread; waits for the previous work first (rethrowing its exception)
  void start(std::function<void()> work);
  /// waits for the work started last, if any; rethrows the exception it threw
  void wait();

 private:
  std::thread worker_;
  std::exception_ptr error_;
};

}  // namespace vild
