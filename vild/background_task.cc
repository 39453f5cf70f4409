#include "vild/background_task.h"

#include <ATen/Parallel.h>

#include <utility>

namespace vild {

BackgroundTask::~BackgroundTask() {
  if (worker_.joinable()) worker_.join();
}

void BackgroundTask::run(std::function<void()> work, bool on_thread) {
  wait();
  if (!on_thread) {
    work();
    return;
  }
  // the new thread's torch ops use the caller's intra-op thread count (else OpenMP's default,
  // all cores, and the evaluation would fight the training thread for them)
  worker_ = std::thread([this, work = std::move(work), threads = at::get_num_threads()] {
    at::set_num_threads(threads);
    try {
      work();
    } catch (...) {
      error_ = std::current_exception();
    }
  });
}

void BackgroundTask::wait() {
  if (worker_.joinable()) worker_.join();
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
}

}  // namespace vild
