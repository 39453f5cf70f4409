#include "vild/task_pool.h"

#include <ATen/Parallel.h>

#include <chrono>
#include <utility>

namespace vild {

namespace {

// how long idle workers and waiting callers spin before they sleep: long enough to bridge the
// gaps between one update's tasks, unless another thread of the process (a BackgroundTask's work,
// the asynchronous evaluation) could use the core meanwhile
constexpr auto kSpin = std::chrono::microseconds(300);
constexpr auto kShortSpin = std::chrono::microseconds(30);

std::atomic<int> g_background_work{0};  // BackgroundScopes alive

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

// spins until done() or spin_time() has passed; true when done() held
template <class Done>
bool spin_until(Done done) {
  const auto deadline = std::chrono::steady_clock::now() + TaskPool::spin_time();
  for (int i = 0;; ++i) {
    if (done()) return true;
    if ((i & 63) == 63 && std::chrono::steady_clock::now() > deadline) return false;
    cpu_relax();
  }
}

}  // namespace

TaskPool::BackgroundScope::BackgroundScope() {
  g_background_work.fetch_add(1, std::memory_order_relaxed);
}

TaskPool::BackgroundScope::~BackgroundScope() {
  g_background_work.fetch_sub(1, std::memory_order_relaxed);
}

std::chrono::microseconds TaskPool::spin_time() {
  return g_background_work.load(std::memory_order_relaxed) > 0 ? kShortSpin : kSpin;
}

TaskPool::TaskPool(int threads) : intra_op_threads_(at::get_num_threads()) {
  for (int i = 1; i < threads; ++i) {
    workers_.emplace_back([this] {
      at::set_num_threads(intra_op_threads_);
      worker_loop();
    });
  }
}

TaskPool::~TaskPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  work_cv_.notify_all();
  for (auto& w : workers_) w.join();
}

bool TaskPool::claim(Task& task) {
  int expected = 0;
  return task.state.compare_exchange_strong(expected, 1, std::memory_order_acq_rel);
}

void TaskPool::finish(Task& task) {
  try {
    task.fn();
  } catch (...) {
    task.error = std::current_exception();
  }
  {
    // under the lock, so a waiter cannot miss the notification between its check and its wait
    std::lock_guard<std::mutex> lock(mutex_);
    task.state.store(2, std::memory_order_release);
  }
  done_cv_.notify_all();
}

void TaskPool::worker_loop() {
  for (;;) {
    Handle task;
    spin_until([this] { return queued_.load(std::memory_order_acquire) > 0 || stop_.load(); });
    {
      std::unique_lock<std::mutex> lock(mutex_);
      work_cv_.wait(lock, [this] { return stop_ || !queue_.empty(); });
      if (stop_) return;
      task = std::move(queue_.front());
      queue_.pop_front();
      queued_.fetch_sub(1, std::memory_order_relaxed);
    }
    // the caller may have run it already while waiting for it
    if (claim(*task)) finish(*task);
  }
}

TaskPool::Handle TaskPool::submit(std::function<void()> fn) { return enqueue(std::move(fn), false); }

TaskPool::Handle TaskPool::submit_first(std::function<void()> fn) {
  return enqueue(std::move(fn), true);
}

TaskPool::Handle TaskPool::enqueue(std::function<void()> fn, bool first) {
  auto task = std::make_shared<Task>();
  task->fn = std::move(fn);
  if (!workers_.empty()) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (first)
        queue_.push_front(task);
      else
        queue_.push_back(task);
      queued_.fetch_add(1, std::memory_order_release);
    }
    work_cv_.notify_one();
  }
  return task;
}

TaskPool::Handle TaskPool::try_pop() {
  if (queued_.load(std::memory_order_acquire) == 0) return nullptr;
  std::lock_guard<std::mutex> lock(mutex_);
  if (queue_.empty()) return nullptr;
  Handle task = std::move(queue_.front());
  queue_.pop_front();
  queued_.fetch_sub(1, std::memory_order_relaxed);
  return task;
}

void TaskPool::wait(const Handle& task) {
  if (claim(*task)) {
    finish(*task);
  } else {
    auto done = [&] { return task->state.load(std::memory_order_acquire) == 2; };
    // while it runs elsewhere, run what is queued (e.g. the pieces that task submits itself)
    while (!done()) {
      if (Handle other = try_pop()) {
        if (claim(*other)) finish(*other);
        continue;
      }
      if (spin_until([&] { return done() || queued_.load(std::memory_order_acquire) > 0; }))
        continue;
      std::unique_lock<std::mutex> lock(mutex_);
      done_cv_.wait(lock, done);
    }
  }
  if (task->error) std::rethrow_exception(task->error);
}

bool TaskPool::cancel(const Handle& task) {
  if (claim(*task)) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      task->state.store(2, std::memory_order_release);
    }
    done_cv_.notify_all();
    return true;
  }
  try {
    wait(task);
  } catch (...) {
  }
  return false;
}

void TaskPool::run(const std::vector<std::function<void()>>& fns) {
  if (fns.empty()) return;
  std::vector<Handle> tasks;
  tasks.reserve(fns.size());
  for (size_t i = 1; i < fns.size(); ++i) tasks.push_back(submit(fns[i]));
  std::exception_ptr first;
  try {
    fns[0]();
  } catch (...) {
    first = std::current_exception();
  }
  try {
    wait_all(tasks);
  } catch (...) {
    if (!first) first = std::current_exception();
  }
  if (first) std::rethrow_exception(first);
}

void TaskPool::wait_all(const Handle* tasks, size_t count) {
  std::exception_ptr first;
  for (size_t i = 0; i < count; ++i) {
    try {
      wait(tasks[i]);
    } catch (...) {
      if (!first) first = std::current_exception();
    }
  }
  if (first) std::rethrow_exception(first);
}

}  // namespace vild
