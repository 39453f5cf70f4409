#include "vild/background_task.h"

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
  worker_ = std::thread([this, work = std::move(work)] {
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
