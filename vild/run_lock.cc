#include "vild/run_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <string>

#include "vild/atomic_file.h"
#include "vild/error.h"

namespace vild {

RunLock::RunLock(const std::string& path, const std::string& what) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  VILD_CHECK(fd >= 0, "cannot open the lock file '", path, "': ", std::strerror(errno),
             " (is the directory writable?)");
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(fd);
    if (err != EWOULDBLOCK) throw Error("cannot lock '" + path + "': " + std::strerror(err));
    const long pid = holder_pid(path);
    throw Error(what + " is in use by " +
                (pid > 0 ? "process " + std::to_string(pid) : std::string("another process")) +
                " (" + path + " is locked); wait for it to end or stop it first");
  }
  // record our PID (the lock is ours: nobody else writes the file meanwhile)
  const std::string text = std::to_string(static_cast<long>(::getpid())) + "\n";
  if (::ftruncate(fd, 0) == 0) {
    const ssize_t w = ::pwrite(fd, text.data(), text.size(), 0);
    (void)w;  // the PID is informative only; the lock holds without it
  }
  fd_ = fd;
}

RunLock RunLock::try_lock(const std::string& path, Mode mode) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  VILD_CHECK(fd >= 0, "cannot open the lock file '", path, "': ", std::strerror(errno),
             " (is the directory writable?)");
  RunLock lock;
  if (::flock(fd, (mode == Mode::kShared ? LOCK_SH : LOCK_EX) | LOCK_NB) != 0) {
    const int err = errno;
    ::close(fd);
    if (err != EWOULDBLOCK) throw Error("cannot lock '" + path + "': " + std::strerror(err));
    return lock;
  }
  if (mode == Mode::kExclusive) {
    const std::string text = std::to_string(static_cast<long>(::getpid())) + "\n";
    if (::ftruncate(fd, 0) == 0) {
      const ssize_t w = ::pwrite(fd, text.data(), text.size(), 0);
      (void)w;
    }
  }
  lock.fd_ = fd;
  return lock;
}

RunLock::RunLock(RunLock&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }

RunLock& RunLock::operator=(RunLock&& o) noexcept {
  if (this != &o) {
    release();
    fd_ = o.fd_;
    o.fd_ = -1;
  }
  return *this;
}

RunLock::~RunLock() { release(); }

void RunLock::release() {
  if (fd_ >= 0) ::close(fd_);  // closing the last descriptor drops the flock
  fd_ = -1;
}

bool RunLock::is_locked(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool locked = ::flock(fd, LOCK_EX | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  ::close(fd);  // drops the lock if we just took it
  return locked;
}

long RunLock::holder_pid(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return -1;
  char buf[32] = {0};
  const ssize_t n = ::read(fd, buf, sizeof(buf) - 1);
  ::close(fd);
  if (n <= 0) return -1;
  char* end = nullptr;
  const long pid = std::strtol(buf, &end, 10);
  return end != buf && pid > 0 ? pid : -1;
}

RunLock lock_run_dir(const std::string& dir) {
  RunLock lock(dir + "/run.lock", "run directory " + dir);
  // the directory is ours now: temp files of a writer that was killed or failed go
  remove_stale_temp_files(dir);
  remove_stale_temp_files(dir + "/checkpoints");
  return lock;
}

}  // namespace vild
