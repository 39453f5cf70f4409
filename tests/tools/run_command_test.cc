// `vild train` / `vild bc` options through CLI11's config reading: a run's config.toml gives its
// options back on --resume with every value whole (a --demos pattern with spaces), the command
// line overriding them.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/tools/test_util.h"
#include "vild/run_dir.h"

namespace vild {
namespace {

namespace fs = std::filesystem;
using test::run_vild;

const std::string kData = std::string(VILD_SHARED_DIR) + "/datasets/vild/TRAJ_h5/Pendulum-v0";

// a directory "<tmp>/dir with space" holding two Pendulum demonstration files
std::string spaced_demos(const std::string& root) {
  const std::string dir = root + "/dir with space";
  fs::create_directories(dir);
  for (const char* f : {"Pendulum-v0_TRAJ-N1000_normal0.01.h5", "Pendulum-v0_TRAJ-N1000_normal1.00.h5"})
    fs::copy_file(kData + "/" + f, dir + "/" + f);
  return dir;
}

int64_t last_step(const std::string& progress_csv) {
  std::ifstream in(progress_csv);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return std::stoll(last.substr(0, last.find(',')));
}

class SpacedDemos : public ::testing::TestWithParam<const char*> {};

TEST_P(SpacedDemos, SurviveResume) {
  const auto root = fs::temp_directory_path() /
                    ("vild_spaced_" + std::string(GetParam()) + "_" + std::to_string(::getpid()));
  fs::remove_all(root);
  const std::string demos = spaced_demos(root.string());
  const std::string out = (root / "run").string();
  const std::string cmd =
      std::string(GetParam()) == std::string("bc")
          ? "bc --method bc --env Pendulum-v0 --eval-every 50 --eval-episodes 1 --bc.batch-size 32"
          : "train --algo trpo --method gail --env Pendulum-v0 --eval-every 200 --eval-episodes 1 "
            "--trpo.batch-size 200";
  const std::string half = std::string(GetParam()) == std::string("bc") ? "100" : "400";
  const std::string full = std::string(GetParam()) == std::string("bc") ? "200" : "800";
  auto r = run_vild(cmd + " --demos '" + demos + "/*.h5' --steps " + half + " --out " + out +
                    " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // the config holds the pattern as one value; --resume reads it back whole
  EXPECT_NE(read_text_file(RunDir{out}.config()).find("dir with space/*.h5"), std::string::npos);
  r = run_vild(std::string(GetParam()) + " --resume " + out + " --steps " + full + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(last_step(RunDir{out}.progress_csv()), std::stoll(full));
  const std::string summary = read_text_file(RunDir{out}.summary_json());
  EXPECT_NE(summary.find("dir with space/Pendulum-v0_TRAJ-N1000_normal1.00.h5"), std::string::npos)
      << summary;
  fs::remove_all(root);
}

INSTANTIATE_TEST_SUITE_P(Commands, SpacedDemos, ::testing::Values("bc", "train"));

TEST(RunCommand, ResumeOfADirectoryWithoutConfigFailsClearly) {
  const auto r = run_vild("bc --resume /nonexistent/run --quiet");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("/nonexistent/run/config.toml"), std::string::npos) << r.output;
}

// a resume that would continue a checkpoint with another learner is refused: the loop state
// names the run's env and its trainer (train) or method (bc)
TEST(RunCommand, ResumeWithAnotherLearnerIsRefusedNamingBoth) {
  const std::string demos = " --demos '" + kData + "/Pendulum-v0_TRAJ-N1000_normal0.01.h5'";
  const std::vector<std::vector<std::string>> cases = {
      {"train --algo trpo --env Pendulum-v0 --eval-every 200 --trpo.batch-size 200 --steps 400",
       "train --algo ppo --steps 800", "is for Pendulum-v0/trpo, not Pendulum-v0/ppo"},
      {"bc --method bc --env Pendulum-v0 --eval-every 50 --bc.batch-size 32 --steps 100" + demos,
       "bc --method coteaching --steps 200", "is for Pendulum-v0/bc, not Pendulum-v0/coteaching"}};
  for (const auto& c : cases) {
    const auto out =
        fs::temp_directory_path() / ("vild_other_learner_" + std::to_string(::getpid()));
    fs::remove_all(out);
    auto r = run_vild(c[0] + " --quiet --out " + out.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const std::string before = read_text_file(RunDir{out.string()}.progress_csv());
    r = run_vild(c[1] + " --quiet --resume " + out.string());
    EXPECT_NE(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find(c[2]), std::string::npos) << r.output;
    // nothing already saved is lost
    EXPECT_EQ(read_text_file(RunDir{out.string()}.progress_csv()), before);
    fs::remove_all(out);
  }
}

}  // namespace
}  // namespace vild
