// vild/time_account.h: the parts of a run's time and their printed breakdown
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "vild/time_account.h"

namespace vild {
namespace {

TEST(TimeAccount, AddsPartsAndTakesSubPartsFromUpdateMetrics) {
  TimeAccount t;
  t.add("env_step", 1.5);
  t.add("rl_update", 2.0);
  t.add("env_step", 0.5);
  // "time/<x>_ms" become "<part>.<x>" seconds; the whole update and other metrics are left out
  t.add_metric_times("rl_update", {{"loss/policy", 3.0},
                                   {"time/cg_ms", 250.0},
                                   {"time/update_ms", 2000.0},
                                   {"time/_ms", 7.0},
                                   {"timer/x_ms", 9.0}});
  t.add_metric_times("rl_update", {{"time/cg_ms", 250.0}});
  ASSERT_EQ(t.parts().size(), 3u);
  EXPECT_EQ(t.parts()[0].first, "env_step");
  EXPECT_DOUBLE_EQ(t.seconds("env_step"), 2.0);
  EXPECT_DOUBLE_EQ(t.seconds("rl_update.cg"), 0.5);
  EXPECT_DOUBLE_EQ(t.seconds("rl_update.update"), 0.0);
  EXPECT_DOUBLE_EQ(t.seconds("never"), 0.0);
  // sub-parts are inside their part: only the undotted parts add up
  EXPECT_DOUBLE_EQ(t.top_level_sum(), 4.0);
  EXPECT_DOUBLE_EQ(t.top_level_sum({"rl_update"}), 2.0);
}

TEST(TimeAccount, OrderedFollowsAStepWithSubPartsAfterTheirPart) {
  TimeAccount t;
  for (const char* p : {"evaluation", "mystery", "rl_update.cg", "logging", "rl_update",
                        "env_step", "pretrain", "rl_update.gae"})
    t.add(p, 1.0);
  std::vector<std::string> names;
  for (const auto& [n, s] : t.ordered()) names.push_back(n);
  EXPECT_EQ(names, (std::vector<std::string>{"pretrain", "env_step", "rl_update", "rl_update.cg",
                                             "rl_update.gae", "evaluation", "logging",
                                             "mystery"}));
}

TEST(TimeAccount, BreakdownShowsSharesSubPartsAndTheRest) {
  TimeAccount t;
  t.add("env_step", 2.0);
  t.add("rl_update", 5.0);
  t.add("rl_update.cg", 1.0);
  t.add("evaluation", 4.0);
  const std::string s = format_time_breakdown(t.parts(), 10.0, {"evaluation"});
  EXPECT_NE(s.find("where the 10.0 s went"), std::string::npos) << s;
  EXPECT_NE(s.find("env_step"), std::string::npos) << s;
  EXPECT_NE(s.find(" 20.0%"), std::string::npos) << s;      // env_step 2 of 10 s
  EXPECT_NE(s.find("    cg "), std::string::npos) << s;     // indented under rl_update
  EXPECT_NE(s.find("overlapping"), std::string::npos) << s;  // evaluation on its own thread
  // other = 10 - (2 + 5), the evaluation's 4 s overlap and do not count
  EXPECT_NE(s.find("other                              3.0 s  30.0%"), std::string::npos) << s;
}

}  // namespace
}  // namespace vild
