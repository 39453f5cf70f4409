#include "vild/background_task.h"

#include <ATen/Parallel.h>
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>

#include <fstream>
#include <string>
#include <utility>

#include "vild/task_pool.h"

namespace vild {

namespace {

// whether this process may move a thread from SCHED_IDLE back to SCHED_OTHER at nice 0: the
// kernel asks for CAP_SYS_NICE or RLIMIT_NICE >= 20 (sched(7))
bool check_may_raise_back() {
  rlimit lim{};
  if (getrlimit(RLIMIT_NICE, &lim) == 0 && (lim.rlim_cur == RLIM_INFINITY || lim.rlim_cur >= 20))
    return true;
  std::ifstream status("/proc/self/status");
  constexpr unsigned kCapSysNice = 23;
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("CapEff:", 0) != 0) continue;
    try {
      return (std::stoull(line.substr(7), nullptr, 16) >> kCapSysNice) & 1U;
    } catch (const std::exception&) {
      return false;
    }
  }
  return false;
}

// asked once per process (run() starts a thread every evaluation)
bool may_raise_back() {
  static const bool may = check_may_raise_back();
  return may;
}

bool set_policy(pthread_t thread, int policy) {
  sched_param param{};
  param.sched_priority = 0;
  return pthread_setschedparam(thread, policy, &param) == 0;
}

}  // namespace

BackgroundTask::~BackgroundTask() { join(); }

void BackgroundTask::join() {
  if (!worker_.joinable()) return;
  {
    // the caller now waits for the work: it runs at the normal priority from here on
    std::lock_guard<std::mutex> lock(priority_mutex_);
    raise_requested_ = true;
    if (idle_applied_) set_policy(worker_.native_handle(), SCHED_OTHER);
  }
  worker_.join();
}

void BackgroundTask::run(std::function<void()> work, bool on_thread) {
  wait();
  idle_applied_ = false;
  raise_requested_ = false;
  if (!on_thread) {
    work();
    return;
  }
  const bool lower = priority_ == Priority::kIdle && may_raise_back();
  // the new thread's torch ops use the caller's intra-op thread count (else OpenMP's default,
  // all cores, and the evaluation would fight the training thread for them)
  worker_ = std::thread([this, work = std::move(work), threads = at::get_num_threads(), lower] {
    at::set_num_threads(threads);
    if (lower) {
      std::lock_guard<std::mutex> lock(priority_mutex_);
      if (!raise_requested_) idle_applied_ = set_policy(pthread_self(), SCHED_IDLE);
    }
    const TaskPool::BackgroundScope beside;  // the pools' threads leave it their idle cycles
    try {
      work();
    } catch (...) {
      error_ = std::current_exception();
    }
  });
}

void BackgroundTask::wait() {
  join();
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
}

}  // namespace vild
