// vild::BackgroundTask: the work runs on a second thread (or inline), its exception reaches
// wait(), and kIdle runs the thread at SCHED_IDLE until the caller waits for it.
#include "vild/background_task.h"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

#include "vild/task_pool.h"

namespace vild {
namespace {

// the calling thread's scheduling class, or its nice value where the class is SCHED_OTHER
struct Scheduling {
  int policy = -1;
  int nice = 0;
};

Scheduling this_thread_scheduling() {
  Scheduling s;
  sched_param param{};
  pthread_getschedparam(pthread_self(), &s.policy, &param);
  s.nice = getpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)));
  return s;
}

bool is_lowered(const Scheduling& s) { return s.policy == SCHED_IDLE || s.nice == 19; }

TEST(BackgroundTask, RunsOnASecondThreadOrInlineAndRethrowsInWait) {
  BackgroundTask task;
  std::thread::id ran_on;
  task.run([&] { ran_on = std::this_thread::get_id(); }, /*on_thread=*/true);
  task.wait();
  EXPECT_NE(ran_on, std::this_thread::get_id());
  task.run([&] { ran_on = std::this_thread::get_id(); }, /*on_thread=*/false);
  EXPECT_EQ(ran_on, std::this_thread::get_id());

  task.run([] { throw std::runtime_error("eval failed"); }, /*on_thread=*/true);
  EXPECT_THROW(task.wait(), std::runtime_error);
  EXPECT_NO_THROW(task.wait());  // the error is reported once
  EXPECT_THROW(task.run([] { throw std::runtime_error("inline"); }, false), std::runtime_error);
}

TEST(BackgroundTask, WorkOnASecondThreadShortensThePoolsSpinUntilItEnds) {
  using std::chrono::microseconds;
  const microseconds normal = TaskPool::spin_time();
  BackgroundTask task;
  std::atomic<bool> started{false}, release{false};
  microseconds inside{0};
  task.run(
      [&] {
        inside = TaskPool::spin_time();
        started = true;
        while (!release) std::this_thread::sleep_for(std::chrono::milliseconds(1));
      },
      /*on_thread=*/true);
  while (!started) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_LT(inside, normal);
  EXPECT_EQ(TaskPool::spin_time(), inside);  // process-wide: the caller's pool threads too
  release = true;
  task.wait();
  EXPECT_EQ(TaskPool::spin_time(), normal);
  // inline work runs on the caller's thread: nothing beside the pools, the normal spin
  task.run([&] { inside = TaskPool::spin_time(); }, /*on_thread=*/false);
  EXPECT_EQ(inside, normal);
}

TEST(BackgroundTask, IdleRunsAtSchedIdleUntilTheCallerWaitsThenAtTheNormalPriority) {
  const Scheduling caller_before = this_thread_scheduling();
  if (is_lowered(caller_before)) GTEST_SKIP() << "the test runner itself runs at a lowered priority";

  BackgroundTask idle(BackgroundTask::Priority::kIdle);
  std::atomic<bool> started{false}, go{false};
  Scheduling running, after_wait_began;
  idle.run(
      [&] {
        running = this_thread_scheduling();
        started = true;
        while (!go) std::this_thread::sleep_for(std::chrono::microseconds(100));
        // wait() has begun (or is about to): it raises this thread back
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
        do {
          after_wait_began = this_thread_scheduling();
          std::this_thread::sleep_for(std::chrono::microseconds(100));
        } while (is_lowered(after_wait_began) && std::chrono::steady_clock::now() < deadline);
      },
      /*on_thread=*/true);
  while (!started) std::this_thread::sleep_for(std::chrono::microseconds(100));
  // the caller goes on meanwhile at its own priority
  EXPECT_EQ(this_thread_scheduling().policy, caller_before.policy);
  EXPECT_EQ(this_thread_scheduling().nice, caller_before.nice);
  go = true;
  idle.wait();
  if (!idle.idle_applied()) {
    EXPECT_FALSE(is_lowered(running));  // a process that could not raise it back never lowers
    GTEST_SKIP() << "this process may not raise a thread back from SCHED_IDLE";
  }
  EXPECT_EQ(running.policy, SCHED_IDLE);
  EXPECT_EQ(after_wait_began.policy, SCHED_OTHER);
  EXPECT_EQ(after_wait_began.nice, caller_before.nice);

  // inline work keeps the caller's priority
  Scheduling seen;
  idle.run([&] { seen = this_thread_scheduling(); }, /*on_thread=*/false);
  EXPECT_FALSE(is_lowered(seen));
  EXPECT_FALSE(idle.idle_applied());

  BackgroundTask normal;
  normal.run([&] { seen = this_thread_scheduling(); }, /*on_thread=*/true);
  normal.wait();
  EXPECT_FALSE(is_lowered(seen)) << "policy " << seen.policy << ", nice " << seen.nice;
  EXPECT_FALSE(normal.idle_applied());
}

}  // namespace
}  // namespace vild
