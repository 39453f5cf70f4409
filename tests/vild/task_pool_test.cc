// vild::TaskPool: every task runs exactly once, the caller helps, exceptions reach the waiter.
#include "vild/task_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

namespace vild {
namespace {

TEST(TaskPool, EveryTaskRunsOnceWithAndWithoutWorkers) {
  for (int threads : {1, 2, 3}) {
    TaskPool pool(threads);
    EXPECT_EQ(pool.threads(), threads);
    std::vector<std::atomic<int>> runs(50);
    std::vector<std::function<void()>> fns;
    for (size_t i = 0; i < runs.size(); ++i) fns.emplace_back([&runs, i] { ++runs[i]; });
    for (int round = 0; round < 20; ++round) pool.run(fns);
    for (auto& r : runs) EXPECT_EQ(r.load(), 20) << "threads " << threads;
  }
}

TEST(TaskPool, NoWorkersRunsInsideWaitInWaitOrder) {
  TaskPool pool(1);
  std::vector<int> order;
  auto a = pool.submit([&] { order.push_back(1); });
  auto b = pool.submit([&] { order.push_back(2); });
  EXPECT_TRUE(order.empty());  // nothing runs before its wait
  pool.wait(b);
  pool.wait(a);
  pool.wait(a);  // a finished task: returns at once
  EXPECT_EQ(order, (std::vector<int>{2, 1}));
}

TEST(TaskPool, WorkerRunsTasksWhileTheCallerWorks) {
  TaskPool pool(2);
  std::atomic<bool> started{false};
  std::thread::id ran_on;
  auto t = pool.submit([&] {
    ran_on = std::this_thread::get_id();
    started = true;
  });
  // the caller does not wait: the worker picks the task up on its own
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!started && std::chrono::steady_clock::now() < deadline) std::this_thread::yield();
  EXPECT_TRUE(started.load());
  pool.wait(t);
  EXPECT_NE(ran_on, std::this_thread::get_id());
}

// a caller waiting for a task that a worker runs runs the tasks it queued (SAC's update task
// submits its critics' and actor halves' pieces while the train loop's thread waits for it)
TEST(TaskPool, AWaiterRunsTheQueuedPiecesOfATaskRunningElsewhere) {
  TaskPool pool(2);
  std::atomic<bool> outer_started{false}, piece_done{false}, piece_seen{false};
  std::thread::id outer_on, piece_on;
  auto outer = pool.submit([&] {
    outer_on = std::this_thread::get_id();
    outer_started = true;
    auto piece = pool.submit([&] {
      piece_on = std::this_thread::get_id();
      piece_done = true;
    });
    // only someone else can run the piece: this task does not wait for it but for its effect
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (!piece_done && std::chrono::steady_clock::now() < deadline) std::this_thread::yield();
    piece_seen = piece_done.load();
    pool.wait(piece);
  });
  // let the worker take the outer task before waiting for it
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!outer_started && std::chrono::steady_clock::now() < deadline) std::this_thread::yield();
  ASSERT_TRUE(outer_started.load());
  pool.wait(outer);
  EXPECT_NE(outer_on, std::this_thread::get_id());
  EXPECT_TRUE(piece_seen.load()) << "the waiting caller left the queued piece alone";
  EXPECT_EQ(piece_on, std::this_thread::get_id());
}

TEST(TaskPool, SubmitFirstQueuesAheadOfTheWaitingTasks) {
  TaskPool pool(2);
  std::atomic<bool> busy{false}, release{false};
  std::mutex m;
  std::vector<int> order;
  auto record = [&](int i) {
    std::lock_guard<std::mutex> lock(m);
    order.push_back(i);
  };
  auto blocker = pool.submit([&] {
    busy = true;
    while (!release) std::this_thread::yield();
  });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!busy && std::chrono::steady_clock::now() < deadline) std::this_thread::yield();
  ASSERT_TRUE(busy.load());
  // the worker is held: both queue, the second ahead of the first
  auto a = pool.submit([&] { record(1); });
  auto b = pool.submit_first([&] { record(2); });
  release = true;
  while (std::chrono::steady_clock::now() < deadline) {
    {
      std::lock_guard<std::mutex> lock(m);
      if (order.size() == 2) break;
    }
    std::this_thread::yield();
  }
  pool.wait(blocker);
  pool.wait(a);
  pool.wait(b);
  EXPECT_EQ(order, (std::vector<int>{2, 1}));
}

TEST(TaskPool, ExceptionsReachTheWaiterAfterEveryTaskEnded) {
  for (int threads : {1, 2}) {
    TaskPool pool(threads);
    std::atomic<int> done{0};
    std::vector<std::function<void()>> fns = {[&] { ++done; },
                                              [&] {
                                                ++done;
                                                throw std::runtime_error("task 1 failed");
                                              },
                                              [&] { ++done; }};
    try {
      pool.run(fns);
      ADD_FAILURE() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "task 1 failed");
    }
    EXPECT_EQ(done.load(), 3);
    auto t = pool.submit([] { throw std::logic_error("x"); });
    EXPECT_THROW(pool.wait(t), std::logic_error);
    EXPECT_THROW(pool.wait(t), std::logic_error);  // the error stays with the task
  }
}

TEST(TaskPool, WaitAllEndsEveryTaskThenRethrowsTheFirstError) {
  for (int threads : {1, 2}) {
    TaskPool pool(threads);
    std::atomic<int> done{0};
    std::vector<TaskPool::Handle> tasks;
    tasks.push_back(pool.submit([&] { ++done; }));
    tasks.push_back(pool.submit([&] {
      ++done;
      throw std::runtime_error("first");
    }));
    tasks.push_back(pool.submit([&] {
      ++done;
      throw std::logic_error("second");
    }));
    tasks.push_back(pool.submit([&] { ++done; }));
    try {
      pool.wait_all(tasks);
      ADD_FAILURE() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "first");
    }
    EXPECT_EQ(done.load(), 4);
    pool.wait_all(tasks.data(), 1);  // a task that succeeded waits again without throwing
  }
}

TEST(TaskPool, CancelDropsAnUnstartedTaskAndWaitsForAStartedOne) {
  TaskPool inline_pool(1);
  bool ran = false;
  auto t = inline_pool.submit([&] { ran = true; });
  EXPECT_TRUE(inline_pool.cancel(t));
  inline_pool.wait(t);  // a cancelled task counts as ended
  EXPECT_FALSE(ran);
  auto u = inline_pool.submit([&] { ran = true; });
  inline_pool.wait(u);
  EXPECT_TRUE(ran);
  EXPECT_FALSE(inline_pool.cancel(u));  // already ended

  TaskPool pool(2);
  std::atomic<bool> started{false}, finished{false};
  auto v = pool.submit([&] {
    started = true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    finished = true;
  });
  while (!started) std::this_thread::yield();
  EXPECT_FALSE(pool.cancel(v));  // running: cancel waits for it
  EXPECT_TRUE(finished.load());
}

TEST(TaskPool, SpinsBrieflyWhileABackgroundScopeIsAlive) {
  using std::chrono::microseconds;
  const microseconds normal = TaskPool::spin_time();
  EXPECT_EQ(normal, microseconds(300));
  {
    const TaskPool::BackgroundScope a;
    EXPECT_EQ(TaskPool::spin_time(), microseconds(30));
    {
      const TaskPool::BackgroundScope b;
      EXPECT_EQ(TaskPool::spin_time(), microseconds(30));
    }
    EXPECT_EQ(TaskPool::spin_time(), microseconds(30));  // `a` is still alive
  }
  EXPECT_EQ(TaskPool::spin_time(), normal);
}

}  // namespace
}  // namespace vild
