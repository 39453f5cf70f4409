#include "vild/hdf5_probe.h"

#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>

#include "vild/error.h"
#include "vild/hdf5_file.h"

namespace vild::hdf5 {

namespace {
int default_timeout_s(const std::string& path) {
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(path, ec);
  return 10 + static_cast<int>(ec ? 0 : bytes / 10'000'000);
}
}  // namespace

void survive_in_child(const std::vector<std::string>& paths,
                      const std::function<void(const std::string&)>& read, int timeout_s) {
  if (paths.empty()) return;
  // the child writes the index of each file it starts into a pipe, and its exit (or crash)
  // closes the pipe: the parent knows which file was being read and wakes at once
  int fds[2];
  if (::pipe(fds) != 0) return;  // no pipe to spare: read in-process as before
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    return;
  }
  if (pid == 0) {
    ::close(fds[0]);
    for (uint32_t i = 0; i < paths.size(); ++i) {
      if (::write(fds[1], &i, sizeof i) != static_cast<ssize_t>(sizeof i)) ::_exit(2);
      try {
        read(paths[i]);
      } catch (...) {
        ::_exit(1);  // an error the parent meets again when it reads
      }
    }
    ::_exit(0);
  }
  ::close(fds[1]);
  using Clock = std::chrono::steady_clock;
  uint32_t current = 0;
  int limit_s = timeout_s > 0 ? timeout_s : default_timeout_s(paths[0]);
  auto deadline = Clock::now() + std::chrono::seconds(limit_s);
  bool done = false;
  while (!done) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) break;
    pollfd p{fds[0], POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(left.count()) + 1);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) {
      done = true;
      break;
    }
    if (r == 0) continue;
    uint32_t next = 0;
    const ssize_t got = ::read(fds[0], &next, sizeof next);
    if (got == static_cast<ssize_t>(sizeof next) && next < paths.size()) {
      current = next;  // a new file, a new deadline
      limit_s = timeout_s > 0 ? timeout_s : default_timeout_s(paths[current]);
      deadline = Clock::now() + std::chrono::seconds(limit_s);
    } else {
      done = true;  // end of file: the child has exited
    }
  }
  ::close(fds[0]);
  const std::string& path = paths[current];
  int status = 0;
  if (!done) {
    ::kill(pid, SIGKILL);
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    throw Error(detail::concat(path, ": libhdf5 did not finish reading the file within ", limit_s,
                               " s (it loops on some corrupt metadata); the file is corrupt, ",
                               kRecreateHint));
  }
  pid_t r = -1;
  while ((r = ::waitpid(pid, &status, 0)) < 0 && errno == EINTR) {
  }
  if (r != pid) return;  // SIGCHLD ignored by the program: no status to read
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    if (sig == SIGINT || sig == SIGTERM || sig == SIGHUP)
      return;  // stopped from outside, not by the file
    throw Error(detail::concat(path, ": libhdf5 crashed reading the file (", strsignal(sig),
                               "); its metadata is corrupt, ", kRecreateHint));
  }
}

void survive_in_child(const std::string& path, const std::function<void()>& read, int timeout_s) {
  survive_in_child(
      std::vector<std::string>{path}, [&](const std::string&) { read(); }, timeout_s);
}

}  // namespace vild::hdf5
