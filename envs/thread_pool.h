// envs/thread_pool.h: a fixed pool of worker threads that runs one parallel loop at a time.
#pragma once

#include <atomic>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace vild::envs {

/// Runs fn(task) for task = 0..num_tasks-1 on `num_threads` threads (the caller is one of them).
/// Tasks are assigned statically (task t runs on thread t % num_threads), so work that depends
/// only on the task index gives identical results whatever the thread count. The first exception
/// thrown by a task is rethrown on the caller's thread after every task has finished.
class ThreadPool {
 public:
  explicit ThreadPool(int num_threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int num_threads() const { return num_threads_; }
  void run(int num_tasks, const std::function<void(int)>& fn);

 private:
  void worker_loop(int worker);
  void run_share(int worker);

  int num_threads_;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_cv_, done_cv_;
  uint64_t generation_ = 0;
  int pending_ = 0;
  bool stop_ = false;
  std::atomic<uint64_t> fast_generation_{0};
  std::atomic<int> fast_pending_{0};
  const std::function<void(int)>* fn_ = nullptr;
  int num_tasks_ = 0;
  std::vector<std::exception_ptr> errors_;
};

}  // namespace vild::envs
