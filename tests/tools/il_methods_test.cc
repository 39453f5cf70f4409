// `vild train --method meirl|gail|airl|vail|infogail` end to end on Pendulum-v0 with the shared
// demonstrations: seeded smoke runs (complete, finite progress.csv, the method's summary),
// InfoGAIL's per-context evaluation and best-context report, its exact resume, and `vild eval` /
// `vild export` of one of its contexts.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/test_skip.h"
#include "tests/tools/test_util.h"
#include "vild/json_io.h"
#include "vild/run_dir.h"

namespace vild {
namespace {

namespace fs = std::filesystem;
using test::run_vild;

const std::string kData = std::string(VILD_SHARED_DIR) + "/datasets/vild/TRAJ_h5/Pendulum-v0";

std::string fresh_dir(const std::string& name) {
  const auto d = fs::temp_directory_path() / ("vild_il_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d.string();
}

std::string base_cmd(const std::string& method, int64_t steps) {
  return "train --env Pendulum-v0 --algo trpo --method " + method + " --demos '" + kData +
         "/Pendulum-v0_TRAJ-N1000_normal*.h5' --steps " + std::to_string(steps) +
         " --seed 3 --eval-every 1000 --eval-episodes 2 --quiet";
}

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
};

Csv read_csv(const std::string& path) {
  Csv c;
  std::ifstream in(path);
  std::string line, f;
  std::getline(in, line);
  std::stringstream hs(line);
  while (std::getline(hs, f, ',')) c.header.push_back(f);
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::vector<double> row;
    while (std::getline(ss, f, ',')) row.push_back(f.empty() ? NAN : std::strtod(f.c_str(), nullptr));
    c.rows.push_back(row);
  }
  return c;
}

int column(const Csv& c, const std::string& name) {
  for (size_t i = 0; i < c.header.size(); ++i)
    if (c.header[i] == name) return static_cast<int>(i);
  return -1;
}

class IlMethods : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    if (!fs::exists(kData)) VILD_SKIP_OR_FAIL("no shared Pendulum-v0 data at " << kData);
  }
};

TEST_P(IlMethods, SeededSmokeRunOnPendulum) {
  const std::string m = GetParam();
  const std::string out = fresh_dir(m);
  const auto r = run_vild(base_cmd(m, 3000) + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  RunDir rd{out};
  const Csv c = read_csv(rd.progress_csv());
  ASSERT_EQ(c.rows.size(), 4u);  // steps 0, 1000, 2000, 3000
  const int ret = column(c, "eval_return_mean");
  ASSERT_GE(ret, 0);
  for (const auto& row : c.rows) {
    ASSERT_EQ(row.size(), c.header.size());
    EXPECT_TRUE(std::isfinite(row[static_cast<size_t>(ret)]));
  }
  // the untrained policy's evaluation (step 0, about -1200), then the policy changes with training
  const auto r_at = [&](size_t i) { return c.rows[i][static_cast<size_t>(ret)]; };
  EXPECT_LT(r_at(0), -900.0);
  EXPECT_TRUE(r_at(1) != r_at(0) || r_at(2) != r_at(0) || r_at(3) != r_at(0)) << "no eval changed";
  const Json s = read_json_file(rd.summary_json());
  EXPECT_EQ(s.at("method").get<std::string>(), m);
  EXPECT_TRUE(s.contains(m)) << "summary.json lacks the method's block";
  EXPECT_TRUE(std::isfinite(s.at("final_score").get<double>()));
  // metrics.csv carries the method's losses
  std::ifstream mi(rd.root + "/metrics.csv");
  std::string header;
  std::getline(mi, header);
  EXPECT_NE(header.find(m + "/loss"), std::string::npos) << header;
  // and the learned reward's range on the RL batches (the authors' d_min, d_max)
  const Csv mc = read_csv(rd.root + "/metrics.csv");
  const int lo = column(mc, "reward/batch_min"), hi = column(mc, "reward/batch_max");
  ASSERT_GE(lo, 0) << header;
  ASSERT_GE(hi, 0) << header;
  ASSERT_FALSE(mc.rows.empty());
  for (const auto& row : mc.rows) {
    EXPECT_TRUE(std::isfinite(row[static_cast<size_t>(lo)]));
    EXPECT_LT(row[static_cast<size_t>(lo)], row[static_cast<size_t>(hi)]);
  }
  if (m == "vail") {
    EXPECT_GE(column(c, "vail_beta"), 0);
  }
  // the same seed gives the same evaluations (checked for InfoGAIL, whose contexts add a stream)
  if (m != "infogail") return;
  const std::string out2 = fresh_dir(m + "_again");
  ASSERT_EQ(run_vild(base_cmd(m, 3000) + " --out " + out2).exit_code, 0);
  const Csv c2 = read_csv(RunDir{out2}.progress_csv());
  ASSERT_EQ(c2.rows.size(), c.rows.size());
  for (size_t i = 0; i < c.rows.size(); ++i)
    EXPECT_EQ(c2.rows[i][static_cast<size_t>(ret)], c.rows[i][static_cast<size_t>(ret)]) << i;
}

INSTANTIATE_TEST_SUITE_P(Baselines, IlMethods,
                         ::testing::Values("meirl", "gail", "airl", "vail", "infogail"));

class InfoGailCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kData)) VILD_SKIP_OR_FAIL("no shared Pendulum-v0 data at " << kData);
  }
};

TEST_F(InfoGailCli, EvaluatesEveryContextAndReportsTheBest) {
  const std::string out = fresh_dir("ctx");
  const auto r = run_vild(base_cmd("infogail", 2000) + " --infogail.contexts 3 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  RunDir rd{out};
  const Csv c = read_csv(rd.progress_csv());
  const int mean = column(c, "eval_return_mean");
  std::vector<int> ctx;
  for (int k = 0; k < 3; ++k) ctx.push_back(column(c, "ctx_return_c" + std::to_string(k)));
  for (int k : ctx) ASSERT_GE(k, 0);
  EXPECT_EQ(column(c, "ctx_return_c3"), -1);
  for (const auto& row : c.rows) {
    // eval_return_mean is the mean over all contexts' episodes (equal counts per context)
    const double avg = (row[ctx[0]] + row[ctx[1]] + row[ctx[2]]) / 3.0;
    EXPECT_NEAR(row[static_cast<size_t>(mean)], avg, 1e-3 * std::abs(avg) + 1e-3);
  }
  const Json s = read_json_file(rd.summary_json());
  const int64_t best = s.at("best_context").get<int64_t>();
  ASSERT_GE(best, 0);
  ASSERT_LT(best, 3);
  const auto& per = s.at("context_final_scores");
  ASSERT_EQ(per.size(), 3u);
  for (const auto& p : per) EXPECT_LE(p.get<double>(), s.at("best_context_score").get<double>());
  EXPECT_EQ(s.at("infogail").at("contexts").get<int64_t>(), 3);
  // eval of one context: by default the best one, the same episodes as naming it
  const auto e = run_vild("eval --checkpoint " + out + " --episodes 2 --json");
  ASSERT_EQ(e.exit_code, 0) << e.output;
  const Json je = Json::parse(e.output);
  EXPECT_EQ(je.at("context").get<int64_t>(), best);
  EXPECT_EQ(je.at("context_dim").get<int64_t>(), 3);
  const auto eb = run_vild("eval --checkpoint " + out + " --episodes 2 --json --context " +
                           std::to_string(best));
  ASSERT_EQ(eb.exit_code, 0) << eb.output;
  EXPECT_EQ(Json::parse(eb.output).at("mean_return").get<double>(), je.at("mean_return").get<double>());
  const auto bad = run_vild("eval --checkpoint " + out + " --episodes 1 --context 3");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.output.find("0..2"), std::string::npos) << bad.output;
  // export bakes one context in: the module takes Pendulum's 3-dim observation
  const std::string pt = out + "/policy_c1.pt";
  const auto x = run_vild("export --checkpoint " + out + " --out " + pt + " --context 1 --json");
  ASSERT_EQ(x.exit_code, 0) << x.output;
  EXPECT_EQ(Json::parse(x.output).at("context").get<int64_t>(), 1);
  EXPECT_EQ(Json::parse(x.output).at("obs_dim").get<int64_t>(), 3);
  EXPECT_TRUE(fs::exists(pt));
  // ... and its episodes are those of `vild eval --context 1` (the folded bias changes the
  // float rounding only)
  const auto ev1 = run_vild("eval --checkpoint " + out + " --episodes 3 --seed 5 --json --context 1");
  const auto dp1 = test::run_shell(std::string(VILD_BUILD_DIR) + "/vild_deploy --policy " + pt +
                                   " --episodes 3 --seed 5 --json 2>&1");
  ASSERT_EQ(ev1.exit_code, 0) << ev1.output;
  ASSERT_EQ(dp1.exit_code, 0) << dp1.output;
  const double m_eval = Json::parse(ev1.output).at("mean_return").get<double>();
  const double m_deploy = Json::parse(dp1.output).at("mean_return").get<double>();
  EXPECT_NEAR(m_deploy, m_eval, 1e-3 * std::abs(m_eval)) << ev1.output << "\n" << dp1.output;
  // a plain run has no contexts to choose
  const std::string plain = fresh_dir("plain");
  ASSERT_EQ(run_vild(base_cmd("gail", 1000) + " --out " + plain).exit_code, 0);
  const auto np = run_vild("eval --checkpoint " + plain + " --episodes 1 --context 0");
  EXPECT_NE(np.exit_code, 0);
  EXPECT_NE(np.output.find("no latent contexts"), std::string::npos) << np.output;
}

TEST_F(InfoGailCli, ResumeContinuesExactly) {
  const std::string extra = " --infogail.contexts 3 --checkpoint-every 1000 --checkpoint-interval-s 0";
  const std::string ref = fresh_dir("ctx_ref");
  ASSERT_EQ(run_vild(base_cmd("infogail", 3000) + extra + " --out " + ref).exit_code, 0);
  const std::string half = fresh_dir("ctx_half");
  ASSERT_EQ(run_vild(base_cmd("infogail", 1500) + extra + " --out " + half).exit_code, 0);
  const auto r = run_vild("train --resume " + half + " --steps 3000 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Csv a = read_csv(RunDir{ref}.progress_csv()), b = read_csv(RunDir{half}.progress_csv());
  ASSERT_EQ(a.rows.size(), b.rows.size());
  const int mean = column(a, "eval_return_mean");
  for (size_t i = 0; i < a.rows.size(); ++i)
    EXPECT_EQ(a.rows[i][static_cast<size_t>(mean)], b.rows[i][static_cast<size_t>(mean)]) << i;
}

TEST(IlMethodsSac, AirlAndInfoGailRunUnderSac) {
  if (!fs::exists(kData)) VILD_SKIP_OR_FAIL("no shared Pendulum-v0 data");
  for (const std::string m : {"airl --airl.reference-log-prob true", "infogail --infogail.loss linear --infogail.contexts 2"}) {
    const std::string out = fresh_dir("sac");
    const auto r = run_vild("train --env Pendulum-v0 --algo sac --method " + m + " --demos '" + kData +
                            "/Pendulum-v0_TRAJ-N1000_normal*.h5' --steps 1400 --seed 2 "
                            "--eval-every 700 --eval-episodes 1 --sac.random-steps 1000 "
                            "--sac.update-after 1000 --quiet --out " + out);
    ASSERT_EQ(r.exit_code, 0) << m << "\n" << r.output;
    EXPECT_EQ(read_csv(RunDir{out}.progress_csv()).rows.size(), 3u) << m;
  }
}

}  // namespace
}  // namespace vild
