// vild/run_lock.h: one writer per directory (torch-free). An exclusive flock(2) on a lock file
// (DIR/run.lock for a run of `vild train` / `vild bc`, <out>/runner.lock for `vild experiment
// run`) held for the life of the RunLock; the holder's PID is written into the file so that a
// refused second writer can name it. The kernel drops the lock when the process dies (SIGKILL
// included), so a stale lock file never blocks a resume.
#pragma once

#include <string>

namespace vild {

class RunLock {
 public:
  RunLock() = default;
  /// takes the lock on `path` (created if missing) or throws vild::Error naming the holder's PID:
  /// "<what> is in use by process <pid> (<path> is locked); wait for it to end or stop it first"
  RunLock(const std::string& path, const std::string& what);
  RunLock(RunLock&& o) noexcept;
  RunLock& operator=(RunLock&& o) noexcept;
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;
  ~RunLock();

  bool held() const { return fd_ >= 0; }
  void release();

  /// without throwing on contention: an exclusive lock (the PID recorded, as above) or a shared
  /// one (several holders, none exclusive: `vild experiment run-one` ranks beside each other,
  /// refused while a local runner holds the exclusive lock); not held() when another process
  /// holds a conflicting lock. Throws only when the file cannot be opened or locked at all.
  enum class Mode { kExclusive, kShared };
  static RunLock try_lock(const std::string& path, Mode mode);

  /// true if another process holds the lock on `path` (false when the file does not exist)
  static bool is_locked(const std::string& path);
  /// the PID recorded in `path`, -1 if none can be read
  static long holder_pid(const std::string& path);

 private:
  int fd_ = -1;
};

/// the lock of a run directory: DIR/run.lock, refused with "run directory DIR is in use by
/// process N ..." (train, bc and their --resume take it); once held, removes the "*.tmp" files
/// a killed or failed writer left in DIR and DIR/checkpoints
RunLock lock_run_dir(const std::string& dir);

}  // namespace vild
