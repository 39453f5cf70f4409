// envs::ThreadPool claims tasks dynamically: a thread that is busy (or not scheduled) holds no
// task hostage, every task runs exactly once per run(), and exceptions are the lowest task's
#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "envs/thread_pool.h"

namespace vild::envs {
namespace {

TEST(ThreadPoolClaims, ABlockedThreadHoldsNoTaskHostage) {
  // task 0 waits until every other task is done: with tasks fixed to threads (t % threads) the
  // thread stuck in task 0 would own tasks 2, 4, ... and the run would never finish
  for (int threads : {2, 3}) {
    for (int rep = 0; rep < 20; ++rep) {
      // a fresh pool per run: a pool that measures its runs faster on the caller alone goes on
      // it alone for a while, and this task 0 waits for the others
      ThreadPool tp(threads);
      const int n = 9;
      std::atomic<int> others{0};
      bool timed_out = false;
      tp.run(n, [&](int t) {
        if (t != 0) {
          others.fetch_add(1);
          return;
        }
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
        while (others.load() < n - 1) {
          if (std::chrono::steady_clock::now() > deadline) {
            timed_out = true;
            return;
          }
          std::this_thread::yield();
        }
      });
      ASSERT_FALSE(timed_out) << threads
                              << " threads: the other tasks waited for the blocked thread";
    }
  }
}

TEST(ThreadPoolClaims, AStragglingWorkerSendsTheRunsToTheCaller) {
  // a worker's task takes 5 ms (as if the OS preempted it), the caller's 0.1 ms: after measuring
  // 32 runs each way, the pool keeps the caller alone for the next 32 runs (at least)
  ThreadPool tp(2);
  const auto caller = std::this_thread::get_id();
  auto busy = [](std::chrono::microseconds d) {
    const auto end = std::chrono::steady_clock::now() + d;
    while (std::chrono::steady_clock::now() < end) {
    }
  };
  int runs_with_workers = 0;
  for (int rep = 0; rep < 64; ++rep) {
    std::atomic<int> worker_tasks{0};
    tp.run(4, [&](int) {
      if (std::this_thread::get_id() == caller) {
        busy(std::chrono::microseconds(100));
      } else {
        worker_tasks.fetch_add(1);
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    });
    runs_with_workers += worker_tasks.load() > 0;
  }
  ASSERT_GT(runs_with_workers, 0) << "the worker took no task while the threads were measured";
  for (int rep = 0; rep < 32; ++rep) {
    std::atomic<int> worker_tasks{0};
    tp.run(4, [&](int) {
      if (std::this_thread::get_id() != caller) worker_tasks.fetch_add(1);
      busy(std::chrono::microseconds(100));
    });
    EXPECT_EQ(worker_tasks.load(), 0) << "run " << rep << " after the measurement";
  }
}

TEST(ThreadPoolClaims, EveryTaskOnceAcrossManyShortRuns) {
  for (int threads : {1, 2, 4}) {
    ThreadPool tp(threads);
    std::vector<int> hits(37, 0);
    long expect = 0;
    for (int rep = 0; rep < 20000; ++rep) {
      const int n = 1 + rep % 37;
      expect += n;
      tp.run(n, [&](int t) { hits[static_cast<size_t>(t)]++; });
    }
    long total = 0;
    for (int h : hits) total += h;
    EXPECT_EQ(total, expect) << threads << " threads";
    for (int k = 0; k < 100; ++k) {
      try {
        tp.run(7, [](int t) {
          if (t == 3 || t == 5) throw std::logic_error(std::to_string(t));
        });
        FAIL();
      } catch (const std::logic_error& e) {
        EXPECT_STREQ(e.what(), "3");
      }
    }
  }
}

// runs of 8 tasks of 1 ms on `tp` from the calling thread until a worker has taken some (at most
// 32: the pool's first runs go on its threads), returning the policies the workers' tasks saw
std::vector<int> worker_policies(ThreadPool& tp) {
  const auto caller = std::this_thread::get_id();
  std::vector<int> seen(8, -2);
  std::vector<int> out;
  for (int rep = 0; rep < 32 && out.empty(); ++rep) {
    tp.run(8, [&](int t) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      seen[static_cast<size_t>(t)] =
          std::this_thread::get_id() == caller ? -2 : sched_getscheduler(0);
    });
    for (int p : seen)
      if (p != -2) out.push_back(p);
  }
  return out;
}

bool set_own_policy(int policy) {
  sched_param param{};
  return pthread_setschedparam(pthread_self(), policy, &param) == 0;
}

TEST(ThreadPoolClaims, WorkersRunAtTheCallersSchedulingPolicy) {
  // the pool and its worker start at the normal priority; a caller at SCHED_IDLE (the
  // asynchronous evaluation) has its tasks run at SCHED_IDLE on the worker too, and at the normal
  // priority again once it is raised back
  ThreadPool tp(2);
  std::vector<int> lowered, raised;
  bool could_lower = false, could_raise = false;
  std::thread caller([&] {
    could_lower = set_own_policy(SCHED_IDLE);
    if (!could_lower) return;
    lowered = worker_policies(tp);
    could_raise = set_own_policy(SCHED_OTHER);
    if (could_raise) raised = worker_policies(tp);
  });
  caller.join();
  if (!could_lower) GTEST_SKIP() << "this process may not move a thread to SCHED_IDLE";
  ASSERT_FALSE(lowered.empty()) << "no worker took a task";
  for (int p : lowered) EXPECT_EQ(p, SCHED_IDLE) << "a worker's task ran at another policy";
  if (!could_raise) GTEST_SKIP() << "this process may not raise a thread from SCHED_IDLE";
  ASSERT_FALSE(raised.empty()) << "no worker took a task after the raise";
  for (int p : raised) EXPECT_EQ(p, SCHED_OTHER) << "a worker stayed at SCHED_IDLE";
}

}  // namespace
}  // namespace vild::envs
