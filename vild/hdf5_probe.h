// vild/hdf5_probe.h: reading a file in a forked child first, because libhdf5 1.10 can crash
// (SIGSEGV) or loop forever on some corrupt metadata that no check before it catches. Torch-free
// and libhdf5-free itself: the child runs the caller's read.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace vild::hdf5 {

/// Runs `read` (which reads `path` through vild/hdf5_file.h) once in a forked child process
/// first. Throws "<path>: libhdf5 crashed ... the file is corrupt" if the child dies by a signal,
/// or "... did not finish within N s" after timeout_s (0: 10 s plus 1 s per 10 MB of the file);
/// otherwise returns, and the caller reads in-process (a vild::Error the child hit is met again
/// there). `read` must be torch-free: the child runs it and leaves with _exit. Costs a fork and
/// one more read of the file.
void survive_in_child(const std::string& path, const std::function<void()>& read,
                      int timeout_s = 0);
/// the same for several files in one child (a fork and exit of a process that has LibTorch
/// loaded cost ~15 ms each): read(path) for each in turn; an error names the file it was reading,
/// and the timeout applies to each file
void survive_in_child(const std::vector<std::string>& paths,
                      const std::function<void(const std::string&)>& read, int timeout_s = 0);

}  // namespace vild::hdf5
