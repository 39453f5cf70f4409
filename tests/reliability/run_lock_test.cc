// one writer per run directory (vild/run_lock.h)
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "tests/reliability/test_support.h"
#include "vild/error.h"
#include "vild/run_lock.h"

namespace vild {
namespace {

TEST(RunLock, SecondWriterIsRefusedNamingTheHolder) {
  const std::string dir = test::fresh_dir("lock");
  RunLock first = lock_run_dir(dir);
  ASSERT_TRUE(first.held());
  EXPECT_TRUE(RunLock::is_locked(dir + "/run.lock"));
  EXPECT_EQ(RunLock::holder_pid(dir + "/run.lock"), static_cast<long>(::getpid()));
  try {
    RunLock second = lock_run_dir(dir);
    FAIL() << "the second lock was granted";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("in use by process " + std::to_string(::getpid())), std::string::npos) << m;
    EXPECT_NE(m.find(dir), std::string::npos) << m;
  }
  first.release();
  EXPECT_FALSE(RunLock::is_locked(dir + "/run.lock"));
  RunLock again = lock_run_dir(dir);  // free again once released
  EXPECT_TRUE(again.held());
}

TEST(RunLock, TryLockSharesOrExcludesWithoutThrowing) {
  // the experiment runner's modes: run-one ranks share runner.lock, a local runner excludes them
  const std::string path = test::fresh_dir("trylock") + "/runner.lock";
  RunLock a = RunLock::try_lock(path, RunLock::Mode::kShared);
  RunLock b = RunLock::try_lock(path, RunLock::Mode::kShared);
  EXPECT_TRUE(a.held());
  EXPECT_TRUE(b.held()) << "shared holders coexist";
  EXPECT_FALSE(RunLock::try_lock(path, RunLock::Mode::kExclusive).held()) << "not while shared";
  a.release();
  b.release();
  RunLock x = RunLock::try_lock(path, RunLock::Mode::kExclusive);
  ASSERT_TRUE(x.held());
  EXPECT_EQ(RunLock::holder_pid(path), static_cast<long>(::getpid()));
  EXPECT_FALSE(RunLock::try_lock(path, RunLock::Mode::kShared).held()) << "not while exclusive";
  EXPECT_FALSE(RunLock::try_lock(path, RunLock::Mode::kExclusive).held());
  EXPECT_THROW(RunLock::try_lock("/no/such/dir/x.lock", RunLock::Mode::kShared), Error);
}

TEST(RunLock, AnotherProcessIsRefusedAndADeadHolderFreesTheLock) {
  const std::string dir = test::fresh_dir("lock2");
  int ready[2], go[2];
  ASSERT_EQ(pipe(ready), 0);
  ASSERT_EQ(pipe(go), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    RunLock l = lock_run_dir(dir);
    char c = 1;
    if (write(ready[1], &c, 1) != 1) _exit(3);
    if (read(go[0], &c, 1) != 1) _exit(4);
    _exit(0);  // no destructor: the kernel drops the lock with the process
  }
  char c = 0;
  ASSERT_EQ(read(ready[0], &c, 1), 1);
  try {
    RunLock l = lock_run_dir(dir);
    FAIL() << "granted while the child holds it";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("process " + std::to_string(child)), std::string::npos) << e.what();
  }
  ASSERT_EQ(write(go[1], &c, 1), 1);
  int st = 0;
  waitpid(child, &st, 0);
  RunLock mine = lock_run_dir(dir);
  EXPECT_TRUE(mine.held());
  EXPECT_EQ(RunLock::holder_pid(dir + "/run.lock"), static_cast<long>(::getpid()));
}

TEST(RunLock, TakingTheLockRemovesStaleTempFiles) {
  const std::string dir = test::fresh_dir("lock3");
  std::filesystem::create_directories(dir + "/checkpoints");
  test::spit(dir + "/checkpoints/latest.pt.tmp", "half");
  test::spit(dir + "/checkpoints/buffer_10.pt.tmp.tmp", "half");
  test::spit(dir + "/summary.json.tmp", "half");
  test::spit(dir + "/checkpoints/latest.pt", "kept");
  RunLock l = lock_run_dir(dir);
  EXPECT_FALSE(std::filesystem::exists(dir + "/checkpoints/latest.pt.tmp"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/checkpoints/buffer_10.pt.tmp.tmp"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/summary.json.tmp"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/checkpoints/latest.pt"));
}

}  // namespace
}  // namespace vild
