#include "vild/background_task.h"

#include <utility>

namespace vild {

BackgroundTask::~BackgroundTask() {
  if (worker_.joinable()) worker_.join();
}

void BackgroundTask::start(std::function<void()> work) {
  wait();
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
