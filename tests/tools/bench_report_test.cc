// tools/bench/bench_report.h: our figures beside the authors' (peer_bench.py's JSON), ratios
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tools/bench/bench_report.h"
#include "vild/error.h"

namespace vild::bench {
namespace {

std::string write_temp(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() /
                 ("vild_bench_report_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(p) << text;
  return p.string();
}

// the layout peer_bench.py writes: runs.threads_<n>.timings.<name>.median_us
const char* kPeer = R"({"runs": {
  "threads_1": {"timings": {"iter_vild_sac_humanoid": {"median_us": 91500.0},
                            "trpo_update_halfcheetah_1000": {"median_us": 84000.0}}},
  "threads_2": {"timings": {"iter_vild_sac_humanoid": {"median_us": 80000.0}}}},
  "started": "2026-12-17T22:00:00+0000"})";

TEST(BenchReport, RatiosAgainstThePeerAtTheSameThreadCount) {
  BenchOptions o;
  o.peer_file = write_temp("peer.json", kPeer);
  BenchReport r("t", o);
  r.load_peer();
  r.add({"iter_vild_sac_humanoid", "off-policy step", 10.0, 5.0, false});
  r.add({"iter_vild_sac_humanoid.q_psi", "q_psi step", 1.0, 0.5, true});
  r.add({"ours_only", "a figure the harness lacks", 2.0, NAN, false});
  const auto j = nlohmann::json::parse(r.json());
  const auto& f = j.at("figures").at("iter_vild_sac_humanoid");
  EXPECT_DOUBLE_EQ(f.at("ms_1_thread").get<double>(), 10.0);
  EXPECT_DOUBLE_EQ(f.at("ms_2_threads").get<double>(), 5.0);
  EXPECT_DOUBLE_EQ(f.at("peer_ms_1_thread").get<double>(), 91.5);
  EXPECT_DOUBLE_EQ(f.at("ratio_1_thread").get<double>(), 9.15);
  EXPECT_DOUBLE_EQ(f.at("ratio_2_threads").get<double>(), 16.0);
  EXPECT_EQ(j.at("figures").at("iter_vild_sac_humanoid.q_psi").at("part_of"),
            "iter_vild_sac_humanoid");
  EXPECT_FALSE(j.at("figures").at("ours_only").contains("ratio_1_thread"));
  EXPECT_TRUE(j.at("figures").at("ours_only").at("ms_2_threads").is_null());
  EXPECT_FALSE(j.at("cpu").get<std::string>().empty());
  std::ostringstream text;
  r.print(text);
  EXPECT_NE(text.str().find("9.2x"), std::string::npos) << text.str();
  EXPECT_NE(text.str().find("16.0x"), std::string::npos) << text.str();
  EXPECT_NE(text.str().find("[iter_vild_sac_humanoid]"), std::string::npos) << text.str();
}

TEST(BenchReport, BadPeerFilesGiveAClearError) {
  for (const auto& [name, text] : std::vector<std::pair<std::string, std::string>>{
           {"notjson", "{oops"}, {"noruns", R"({"timings": {}})"}, {"empty", R"({"runs": {}})"}}) {
    BenchOptions o;
    o.peer_file = write_temp(name, text);
    BenchReport r("t", o);
    try {
      r.load_peer();
      ADD_FAILURE() << name << " was accepted";
    } catch (const vild::Error& e) {
      EXPECT_NE(std::string(e.what()).find(o.peer_file), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("peer_bench.py"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace vild::bench
