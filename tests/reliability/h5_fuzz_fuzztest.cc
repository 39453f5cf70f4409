// fuzz pass over the HDF5 demonstration reader: mutated copies of two real small files (the
// authors' Pendulum N1000 demonstrations, with a variable-length string in the global heap, and
// one written by vild, with root attributes) must each give a clean vild::Error or a valid load,
// never a crash, a hang or another exception type. Each copy is read in a forked child so a
// crash is counted (and named) instead of ending the test. VILD_FUZZ_ITERATIONS overrides the
// count per file (default 500); under ASan (tools/test.sh --sanitize) memory errors count as
// crashes. Before the reader's own checks and its child-process probe (vild/hdf5_probe.h), 25 of
// 2000 mutated authors' files crashed, hung or threw std::bad_alloc.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <random>

#include "tests/reliability/test_support.h"
#include "tests/test_skip.h"
#include "vild/demonstrations.h"
#include "vild/error.h"

namespace vild {
namespace {

const std::string kSource =
    std::string(VILD_SHARED_DIR) +
    "/datasets/vild/TRAJ_h5/Pendulum-v0/Pendulum-v0_TRAJ-N1000_normal0.05.h5";

// 0 loaded, 1 vild::Error, 2 another exception, 3 unknown throw; a signal: 100 + signal
int read_in_child(const std::string& path) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    if (devnull >= 0) dup2(devnull, STDERR_FILENO);  // HDF5's own error stack
    alarm(20);                                       // a hang is a failure too (SIGALRM)
    try {
      const DemoFile f = read_demo_file(path);
      (void)f;
      _exit(0);
    } catch (const Error&) {
      _exit(1);
    } catch (const std::exception&) {
      _exit(2);
    } catch (...) {
      _exit(3);
    }
  }
  int st = 0;
  waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 100 + WTERMSIG(st);
}

std::string mutate(const std::string& src, std::mt19937_64& rng, std::string* what) {
  std::string b = src;
  const int kind = static_cast<int>(rng() % 5);
  auto pos = [&] { return static_cast<size_t>(rng() % b.size()); };
  switch (kind) {
    case 0: {  // a few flipped bytes anywhere (the superblock and object headers included)
      const int n = 1 + static_cast<int>(rng() % 8);
      for (int i = 0; i < n; ++i) b[pos()] ^= static_cast<char>(1 + rng() % 255);
      *what = "flip " + std::to_string(n);
      break;
    }
    case 1: {  // flips in the first 4 KiB (metadata)
      const int n = 1 + static_cast<int>(rng() % 16);
      for (int i = 0; i < n; ++i)
        b[rng() % std::min<size_t>(4096, b.size())] ^= static_cast<char>(1 + rng() % 255);
      *what = "meta flip " + std::to_string(n);
      break;
    }
    case 2: {  // truncation
      b.resize(pos());
      *what = "truncate " + std::to_string(b.size());
      break;
    }
    case 3: {  // a zeroed or 0xff block
      const size_t at = pos(), len = std::min<size_t>(1 + rng() % 512, b.size() - at);
      std::fill(b.begin() + static_cast<long>(at), b.begin() + static_cast<long>(at + len),
                rng() % 2 ? '\0' : '\xff');
      *what = "block " + std::to_string(at) + "+" + std::to_string(len);
      break;
    }
    default: {  // an 8-byte field overwritten with an extreme value (sizes, offsets)
      const size_t at = pos() & ~size_t{7};
      const uint64_t v = rng() % 2 ? ~uint64_t{0} : (uint64_t{1} << (rng() % 64));
      for (int i = 0; i < 8 && at + i < b.size(); ++i) b[at + i] = static_cast<char>(v >> (8 * i));
      *what = "field " + std::to_string(at);
      break;
    }
  }
  return b;
}

// mutates `src` `iterations` times into dir/name and reads each copy in a child
void fuzz(const std::string& src, const std::string& dir, const std::string& name, uint64_t seed) {
  const char* env = std::getenv("VILD_FUZZ_ITERATIONS");
  const int iterations = env ? std::atoi(env) : 500;
  const std::string path = dir + "/" + name;
  test::spit(path, src);
  ASSERT_EQ(read_in_child(path), 0) << "the unmutated file must load";
  std::mt19937_64 rng(seed);
  int loaded = 0, errors = 0;
  std::vector<std::string> bad;
  for (int i = 0; i < iterations; ++i) {
    std::string what;
    test::spit(path, mutate(src, rng, &what));
    const int r = read_in_child(path);
    if (r == 0)
      ++loaded;
    else if (r == 1)
      ++errors;
    else if (bad.size() < 20) {
      bad.push_back("#" + std::to_string(i) + " (" + what + "): " +
                    (r >= 100 ? "signal " + std::to_string(r - 100) : "exit " + std::to_string(r)));
      std::filesystem::copy_file(path, dir + "/crash_" + std::to_string(i) + "_" + name,
                                 std::filesystem::copy_options::overwrite_existing);
    }
  }
  std::string list;
  for (const auto& b : bad) list += "  " + b + "\n";
  EXPECT_TRUE(bad.empty()) << bad.size() << " of " << iterations << " mutated copies of " << name
                           << " crashed or threw a non-vild error (copies kept in " << dir << "):\n"
                           << list;
  std::cout << "[fuzz] " << name << ": " << iterations << " mutated files: " << loaded
            << " loaded, " << errors << " clean errors, " << (iterations - loaded - errors)
            << " other\n";
  EXPECT_GT(errors, iterations / 4) << "the mutations should break most files";
}

TEST(H5Fuzz, MutatedAuthorsFilesGiveACleanErrorOrAValidLoad) {
  if (!std::filesystem::exists(kSource)) VILD_SKIP_OR_FAIL("no " << kSource);
  const std::string src = test::slurp(kSource);
  ASSERT_GT(src.size(), 1000u);
  fuzz(src, test::fresh_dir("fuzz_authors"), "Pendulum-v0_TRAJ-N1000_normal0.05.h5", 20261217);
}

// the copies of the authors' file (seed 20261217) that crashed, hung or threw std::bad_alloc
// before the reader's checks and its child-process probe: 20 of the first 2000 (a std::bad_alloc or
// length_error from a corrupt shape, SIGSEGV or a hang in H5HG_read on a corrupt global heap), and
// two of the next 4000 that still crashed in libhdf5's group B-tree code after the checks (only the
// probe turns those into errors)
TEST(H5Fuzz, KnownCrashersGiveACleanError) {
  if (!std::filesystem::exists(kSource)) VILD_SKIP_OR_FAIL("no " << kSource);
  const std::string src = test::slurp(kSource);
  const std::vector<int> known = {0,   103, 223, 327,  428,  508,  520,  543,  608,  631,  694,
                                  728, 862, 924, 1005, 1100, 1128, 1239, 1329, 1618, 2714, 5089};
  const std::string dir = test::fresh_dir("fuzz_known");
  const std::string path = dir + "/Pendulum-v0_TRAJ-N1000_normal0.05.h5";
  std::mt19937_64 rng(20261217);
  size_t next = 0;
  for (int i = 0; next < known.size(); ++i) {
    std::string what;
    const std::string copy = mutate(src, rng, &what);
    if (i != known[next]) continue;
    ++next;
    test::spit(path, copy);
    EXPECT_EQ(read_in_child(path), 1)
        << "copy #" << i << " (" << what << "): expected a vild::Error";
  }
}

TEST(H5Fuzz, MutatedVildFilesGiveACleanErrorOrAValidLoad) {
  // 3 episodes of a Pendulum-sized file, with every provenance attribute
  DemoData d;
  d.obs_dim = 3;
  d.act_dim = 1;
  for (int t = 0; t < 60; ++t) {
    for (int j = 0; j < 3; ++j) d.states.push_back(0.01f * static_cast<float>(t * 3 + j));
    d.actions.push_back(0.1f * static_cast<float>(t % 7));
    d.rewards.push_back(-1.0f);
    d.masks.push_back(t % 20 == 19 ? 0.0f : 1.0f);
  }
  DemoProvenance p;
  p.env_id = "Pendulum-v0";
  p.noise_model = "normal";
  p.noise_level = 0.05;
  p.seed = 3;
  p.expert = "runs/expert";
  const std::string dir = test::fresh_dir("fuzz_vild");
  write_demo_file(dir + "/source.h5", d, p);
  const std::string src = test::slurp(dir + "/source.h5");
  ASSERT_GT(src.size(), 1000u);
  fuzz(src, dir, "Pendulum-v0_vild_normal0.05.h5", 20261218);
}

}  // namespace
}  // namespace vild
