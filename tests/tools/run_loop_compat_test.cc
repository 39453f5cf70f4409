// The run loop keeps its results and its checkpoints across versions: run directories written by
// vild before the one-run-loop redesign (tests/tools/fixtures/v1_runs/<run>: config.toml,
// progress.csv and checkpoints/ of a run stopped half way, and expected.csv, the deterministic
// columns of the same command run to the end by that version) resume to the same progress.csv;
// a checkpoint of an unknown format is refused naming both versions.
#include <gtest/gtest.h>
#include <torch/serialize.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/test_skip.h"
#include "tests/tools/test_util.h"
#include "vild/run_dir.h"

namespace vild {
namespace {

namespace fs = std::filesystem;
using test::run_vild;

const fs::path kFixtures = fs::path(VILD_SOURCE_DIR) / "tests/tools/fixtures/v1_runs";

std::string fresh_dir(const std::string& name) {
  const auto d =
      fs::temp_directory_path() / ("vild_compat_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d.string();
}

using test::deterministic_rows;

// the fixtures were recorded on AVX2 machines: TRPO's and SAC's hand-written passes multiply
// with nets::gemm_out, whose AVX-512 kernel rounds differently, so the runs here use the AVX2
// kernel on every CPU (VILD_GEMM=avx2, nets/gemm.h). Its depth blocking is pinned
// (nets/gemm_kernel.inc): before, it followed the machine's L1 size, so TRPO's products over
// 1000 rows summed in blocks of 336 on a 48 KiB L1 and of 256 on the 32 KiB L1 the fixtures were
// recorded with
test::CommandResult run_vild_as_recorded(const std::string& args) {
  return test::run_shell("VILD_GEMM=avx2 " + std::string(VILD_BUILD_DIR) + "/vild " + args +
                         " 2>&1");
}

// a fixture run copied to a temporary directory, its demonstrations pointed at this checkout's
// shared data (the fixtures were written with /work/shared)
std::string copy_fixture(const std::string& name) {
  const std::string dir = fresh_dir(name);
  fs::copy(kFixtures / name, dir, fs::copy_options::recursive);
  const std::string config = dir + "/config.toml";
  std::string text = read_text_file(config);
  const std::string from = "/work/shared", to = VILD_SHARED_DIR;
  for (size_t p = text.find(from); p != std::string::npos; p = text.find(from, p + to.size()))
    text.replace(p, from.size(), to);
  atomic_write_file(config, text);
  return dir;
}

struct Case {
  const char* name;
  const char* command;  // the command and the full run's --steps
};

class OldRunResumes : public ::testing::TestWithParam<Case> {};

TEST_P(OldRunResumes, ToTheSameProgress) {
  const Case c = GetParam();
  const std::string dir = copy_fixture(c.name);
  const auto r = run_vild_as_recorded(std::string(c.command) + " --resume " + dir + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto got = deterministic_rows(dir + "/progress.csv");
  const auto want = deterministic_rows((kFixtures / c.name / "expected.csv").string());
  ASSERT_GT(want.size(), 2u);
  EXPECT_EQ(got, want);
  // a metrics.csv from before columns were added (VILD's time/q_psi_ms ...) gets the new header,
  // its old rows empty fields for them
  if (file_exists(dir + "/metrics.csv")) {
    std::istringstream text(read_text_file(dir + "/metrics.csv"));
    std::string header, line;
    std::getline(text, header);
    const auto commas = [](const std::string& l) { return std::count(l.begin(), l.end(), ','); };
    int rows = 0;
    for (; std::getline(text, line); ++rows) EXPECT_EQ(commas(line), commas(header)) << line;
    EXPECT_GT(rows, 1);
    if (std::string(c.name) == "trpo_vild") {
      EXPECT_NE(header.find(",time/q_psi_ms,"), std::string::npos) << header;
    }
  }
  fs::remove_all(dir);
}

// trpo_vild: VILD (IS) under TRPO, written by the build of c605f01 (before the run loop redesign
// and before VILD's time/... metrics columns), stopped at 1500 of 3000 steps
INSTANTIATE_TEST_SUITE_P(V1, OldRunResumes,
                         ::testing::Values(Case{"trpo_infogail", "train --steps 3000"},
                                           Case{"trpo_vild", "train --steps 3000"},
                                           Case{"bcd", "bc --steps 400"}),
                         [](const ::testing::TestParamInfo<Case>& p) {
                           return std::string(p.param.name);
                         });

// fresh runs give the progress.csv (wall-clock columns aside) that the version before the
// redesign wrote for the same command (tests/tools/fixtures/v1_progress/<name>.csv; the fixtures
// above cover InfoGAIL/TRPO and BC-D through their expected.csv). `${demos}` in a command stands
// for the authors' ten Pendulum demonstration files; the imitation fixtures were recorded by the
// build of c605f01 (the last commit before the redesign) with /work/shared as the shared folder.
// Re-recorded once since, on purpose (2026-12-22): vild_is, vild_nois, vild_sac, meirl, gail,
// airl here and the expected.csv of trpo_vild and trpo_infogail, when the reward step began to
// take the loss's and the gradient penalty's gradients apart (algo::penalised_step, beside each
// other on two threads) and sum them. Same algorithm, other rounding: the values first differ
// in the 6th-7th significant digit, at the first evaluation after the first reward update
// (then the runs drift apart as RL runs do, up to 5% in MEIRL's last evaluation). Re-recorded
// again, all of them (2026-12-24), when every Linear layer's autograd products moved onto the
// Eigen kernels (nets::linear, nets/linear.h): the policies' sampling passes, the learners' and
// BC's graphs now round as the hand-written passes do. Same algorithms, other rounding: e.g.
// TRPO's last evaluation -1100.27 -> -1101.88, BC's -1095.5786 -> -1095.5786 (s.e. 43.932687 ->
// 43.932676). The v1_runs checkpoints themselves are still c605f01's: they load and resume.
// Re-recorded (2026-12-25): vild_is, vild_nois, vild_sac here and trpo_vild's expected.csv, when
// VILD's executed-action perturbation (noise_t 1e-8) got a random stream of its own (the train
// loop now makes the next update's first q_psi/omega pair before the env step that perturbs).
// Same algorithm, other draws of a 1e-8 noise: vild_is' last evaluation -1806.1086 -> -1804.1595,
// vild_sac's -1441.5021 -> -1450.2699; with --vild.noise-t 0 this build and the one before give
// the same bytes.
// Re-recorded (2026-12-25, later): vild_is, vild_nois, vild_sac here and the expected.csv of
// trpo_vild and bcd, when the posterior's rows went through their own demonstrator's heads only
// (nets::selected_linear) instead of every head and a gather. Same values, other rounding: they
// first differ in the 6th-7th significant digit (vild_is' evaluation at step 1000 -1102.2237 ->
// -1102.224), vild_is' last evaluation -1804.1595 -> -1804.6197, vild_sac's -1450.2699 ->
// -1452.9462, bcd's s.e. 4.6162199 -> 4.616222.
class OldRunReproduces : public ::testing::TestWithParam<Case> {};

std::string with_demos(std::string command) {
  const std::string key = "${demos}";
  const std::string demos = std::string("--demos '") + VILD_SHARED_DIR +
                            "/datasets/vild/TRAJ_h5/Pendulum-v0/Pendulum-v0_TRAJ-N1000_normal*.h5'";
  for (size_t p = command.find(key); p != std::string::npos; p = command.find(key))
    command.replace(p, key.size(), demos);
  return command;
}

TEST_P(OldRunReproduces, ProgressBytes) {
  const Case c = GetParam();
  const std::string command = with_demos(c.command);
  if (command != c.command &&
      !fs::exists(fs::path(VILD_SHARED_DIR) /
                  "datasets/vild/TRAJ_h5/Pendulum-v0/Pendulum-v0_TRAJ-N1000_normal0.01.h5"))
    VILD_SKIP_OR_FAIL(VILD_SHARED_DIR << ": the authors' Pendulum data not found");
  const std::string dir = fresh_dir(std::string("fresh_") + c.name);
  const auto r = run_vild_as_recorded(command +
                                      " --env Pendulum-v0 --seed 3 --eval-episodes 2 --quiet "
                                      "--checkpoint-interval-s 0 --out " +
                                      dir);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto want =
      deterministic_rows((fs::path(VILD_SOURCE_DIR) / "tests/tools/fixtures/v1_progress" /
                          (std::string(c.name) + ".csv"))
                             .string());
  ASSERT_GT(want.size(), 2u);
  EXPECT_EQ(deterministic_rows(dir + "/progress.csv"), want);
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(
    V1, OldRunReproduces,
    ::testing::Values(Case{"trpo", "train --algo trpo --eval-every 500 --steps 3000"},
                      Case{"ppo", "train --algo ppo --eval-every 500 --steps 3000"},
                      Case{"sac",
                           "train --algo sac --sac.random-steps 300 --sac.update-after 300 "
                           "--sac.batch-size 64 --eval-every 200 --steps 1000"}),
    [](const ::testing::TestParamInfo<Case>& p) { return std::string(p.param.name); });

// every imitation method and the BC family through the same comparison (label slow)
INSTANTIATE_TEST_SUITE_P(
    V1Methods, OldRunReproduces,
    ::testing::Values(
        Case{"vild_is",
             "train --algo trpo --method vild --is truncated ${demos} --eval-every 500 --steps "
             "3000"},
        Case{"vild_nois",
             "train --algo trpo --method vild --is none ${demos} --eval-every 500 --steps 3000"},
        Case{"meirl", "train --algo trpo --method meirl ${demos} --eval-every 500 --steps 3000"},
        Case{"gail", "train --algo trpo --method gail ${demos} --eval-every 500 --steps 3000"},
        Case{"airl", "train --algo trpo --method airl ${demos} --eval-every 500 --steps 3000"},
        Case{"vail", "train --algo trpo --method vail ${demos} --eval-every 500 --steps 3000"},
        Case{"vild_sac",
             "train --algo sac --method vild --is truncated ${demos} --sac.random-steps 300 "
             "--sac.update-after 300 --sac.batch-size 64 --eval-every 200 --steps 1000"},
        Case{"gail_ppo", "train --algo ppo --method gail ${demos} --eval-every 500 --steps 3000"},
        Case{"bc", "bc --method bc ${demos} --eval-every 100 --steps 400"},
        Case{"coteaching", "bc --method coteaching ${demos} --eval-every 100 --steps 400"}),
    [](const ::testing::TestParamInfo<Case>& p) { return std::string(p.param.name); });

TEST(OldRunResumes, UnknownFormatIsRefusedNamingTheVersions) {
  const std::string dir = copy_fixture("bcd");
  {
    torch::serialize::OutputArchive ar;
    ar.write("loop_state",
             c10::IValue(std::string(R"({"format":"vild-supervised-checkpoint-0"})")));
    ar.save_to(dir + "/checkpoints/latest.pt");
  }
  const auto r = run_vild("bc --steps 400 --resume " + dir + " --quiet");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("vild-supervised-checkpoint-0"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("vild-supervised-checkpoint-1"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vild
