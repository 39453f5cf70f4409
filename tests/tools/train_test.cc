// `vild train` / `vild eval` end to end: files, resume after SIGKILL, learning, errors
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "tests/tools/test_util.h"
#include "vild/json_io.h"
#include "vild/run_dir.h"

namespace vild {
namespace {

namespace fs = std::filesystem;
using test::run_vild;

std::string fresh_dir(const std::string& name) {
  const auto d = fs::temp_directory_path() / ("vild_train_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d.string();
}

using test::deterministic_rows;

const char* kSmallSac =
    "train --env Pendulum-v0 --algo sac --steps 3000 --seed 4 --eval-every 500 --eval-episodes 3 "
    "--sac.random-steps 500 --sac.update-after 200 --checkpoint-every 500 "
    "--checkpoint-interval-s 0 --quiet";

TEST(Train, WritesRunDirectoryFiles) {
  const std::string out = fresh_dir("files");
  const auto r = run_vild(std::string(kSmallSac) + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  RunDir rd{out};
  ASSERT_TRUE(file_exists(rd.config()));
  ASSERT_TRUE(file_exists(rd.latest_checkpoint()));
  const Json s = read_json_file(rd.summary_json());
  for (const char* k : {"final_score", "steps", "wall_s", "config"}) EXPECT_TRUE(s.contains(k)) << k;
  EXPECT_EQ(s.at("steps").get<int64_t>(), 3000);
  // the kernels the wall times were taken with (vild/blas_info.h)
  EXPECT_EQ(s.at("blas").get<std::string>().rfind("OpenBLAS 0.", 0), 0u) << s.dump();
  // where the time went: every part of a SAC run, non-negative, the parts within the wall time
  // (one pool thread: the evaluation runs in place, on the loop's thread)
  const Json& t = s.at("time");
  double top = 0;
  for (const char* k : {"action_sampling_s", "env_step_s", "storing_s",
                        "rl_update_s", "evaluation_s", "checkpoint_s", "logging_s"}) {
    ASSERT_TRUE(t.contains(k)) << k << " in " << t.dump();
    EXPECT_GT(t.at(k).get<double>(), 0.0) << k;
    top += t.at(k).get<double>();
  }
  const double wall = s.at("wall_s").get<double>();
  EXPECT_LE(top, wall * 1.001) << t.dump();
  EXPECT_NEAR(t.at("other_s").get<double>(), wall - top, 1e-6 * wall) << t.dump();
  EXPECT_LE(t.at("rl_update.critic_s").get<double>() + t.at("rl_update.actor_s").get<double>(),
            t.at("rl_update_s").get<double>());
  EXPECT_NE(r.output.find("where the"), std::string::npos) << r.output;
  const auto rows = deterministic_rows(rd.progress_csv());
  ASSERT_EQ(rows.size(), 1u + 7u);  // header + evaluations at 0, 500, ..., 3000
  const std::string header = read_text_file(rd.progress_csv()).substr(0, 200);
  for (const char* c : {"step", "wall_s", "eval_return_mean", "eval_return_se", "eval_return_min",
                        "eval_return_max"})
    EXPECT_NE(header.find(c), std::string::npos) << c;
  // a second run into the same directory is refused (use --resume)
  const auto again = run_vild(std::string(kSmallSac) + " --out " + out);
  EXPECT_NE(again.exit_code, 0);
  EXPECT_NE(again.output.find("--resume"), std::string::npos) << again.output;
  // vild eval reads the run back
  const auto ev = run_vild("eval --checkpoint " + out + " --episodes 4 --json");
  ASSERT_EQ(ev.exit_code, 0) << ev.output;
  const Json j = Json::parse(ev.output);
  EXPECT_EQ(j.at("training_steps").get<int64_t>(), 3000);
  // how the four episodes ended: Pendulum's all at its 200-step time limit
  ASSERT_EQ(j.at("lengths").size(), 4u) << ev.output;
  EXPECT_EQ(j.at("lengths")[0].get<int>(), 200) << ev.output;
  EXPECT_EQ(j.at("time_limit_ends").get<int>(), 4) << ev.output;
  EXPECT_TRUE(j.at("truncated")[3].get<bool>()) << ev.output;
  EXPECT_DOUBLE_EQ(j.at("mean_length").get<double>(), 200.0) << ev.output;
  EXPECT_EQ(j.at("actions").get<std::string>(), "greedy") << ev.output;
  // --stochastic: the actions sampled from the policy, as in training; reproducible (the
  // trainer's random stream comes from the checkpoint), and other returns than the greedy ones
  const auto st = run_vild("eval --checkpoint " + out + " --episodes 4 --json --stochastic");
  ASSERT_EQ(st.exit_code, 0) << st.output;
  const Json js = Json::parse(st.output);
  EXPECT_EQ(js.at("actions").get<std::string>(), "sampled") << st.output;
  EXPECT_NE(js.at("returns"), j.at("returns")) << st.output;
  EXPECT_EQ(Json::parse(run_vild("eval --checkpoint " + out + " --episodes 4 --json --stochastic")
                            .output)
                .at("returns"),
            js.at("returns"));
}

// starts `vild <args> --out <cut>`, SIGKILLs it once it has a checkpoint and `min_rows` rows of
// progress.csv, resumes it, and checks that it ended as the uninterrupted run in `ref` did
void expect_exact_resume_after_sigkill(const std::string& args, const std::string& ref,
                                       const std::string& cut, size_t min_rows) {
  const std::string cmd = std::string(VILD_BUILD_DIR) + "/vild " + args + " --out " + cut;
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + cmd + " >/dev/null 2>&1").c_str(), nullptr);
    _exit(127);
  }
  RunDir rd{cut};
  bool killed = false, exited = false;
  int status = 0;
  // poll until the condition or the run's end (however slow a loaded machine makes it)
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(20);
  while (!killed && !exited && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    if (file_exists(rd.latest_checkpoint()) && file_exists(rd.progress_csv()) &&
        deterministic_rows(rd.progress_csv()).size() >= min_rows) {
      kill(pid, SIGKILL);
      killed = true;
    } else {
      exited = waitpid(pid, &status, WNOHANG) == pid;
    }
  }
  if (!exited) {
    if (!killed) kill(pid, SIGKILL);  // the deadline passed
    waitpid(pid, &status, 0);
  }
  ASSERT_TRUE(killed) << "the run finished before it could be killed";
  ASSERT_FALSE(file_exists(rd.summary_json()));
  const auto logged_before = deterministic_rows(rd.progress_csv());
  const auto r = run_vild("train --resume " + cut + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto resumed = deterministic_rows(rd.progress_csv());
  // nothing logged before the kill is lost, and the run continues as if never interrupted
  ASSERT_GE(resumed.size(), logged_before.size());
  for (size_t i = 0; i < logged_before.size(); ++i) EXPECT_EQ(resumed[i], logged_before[i]);
  EXPECT_EQ(resumed, deterministic_rows(RunDir{ref}.progress_csv()));
  EXPECT_EQ(read_json_file(rd.summary_json()).at("final_score").get<double>(),
            read_json_file(RunDir{ref}.summary_json()).at("final_score").get<double>());
}

TEST(Train, ResumeAfterSigkillContinuesExactly) {
  const std::string ref = fresh_dir("ref"), cut = fresh_dir("cut");
  ASSERT_EQ(run_vild(std::string(kSmallSac) + " --out " + ref).exit_code, 0);
  // killed once it has written a checkpoint past the first third
  expect_exact_resume_after_sigkill(kSmallSac, ref, cut, 4);
}

// the replay buffer goes into checkpoints as row files, each with the rows since the last one;
// a buffer that wraps around (capacity 1100 of 3000 steps) resumes exactly, and the files whose
// rows were all overwritten are removed
TEST(Train, ReplayBufferRowFilesResumeExactlyAcrossWrapArounds) {
  const std::string args = std::string(kSmallSac) + " --replay-capacity 1100";
  const std::string ref = fresh_dir("rows_ref"), cut = fresh_dir("rows_cut");
  ASSERT_EQ(run_vild(args + " --out " + ref).exit_code, 0);
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(fs::path(ref) / "checkpoints")) {
    const std::string name = e.path().filename().string();
    if (name.rfind("buffer_", 0) == 0) files.push_back(name);
  }
  std::sort(files.begin(), files.end());
  // checkpoints every 500 steps, each writing the rows since the one before. The last (3000 rows,
  // 1900 of them overwritten) needs the files from row 1500 on, the one before it (2500) those
  // from 1000 on, and the 2000 one (previous.pt while the last was written) those from 500 on;
  // the file of rows 0-499 was removed
  EXPECT_EQ(files, (std::vector<std::string>{"buffer_1000_1500.pt", "buffer_1500_2000.pt",
                                             "buffer_2000_2500.pt", "buffer_2500_3000.pt",
                                             "buffer_500_1000.pt"}));
  expect_exact_resume_after_sigkill(args, ref, cut, 5);
}

TEST(Train, OnPolicyResumeContinuesExactly) {
  const std::string base =
      "train --env Pendulum-v0 --algo trpo --steps 4000 --seed 2 --eval-every 1000 "
      "--eval-episodes 2 --checkpoint-every 1000 --checkpoint-interval-s 0 --quiet --out ";
  const std::string ref = fresh_dir("tref");
  ASSERT_EQ(run_vild(base + ref).exit_code, 0);
  // the same run stopped at 2000 steps, then resumed to 4000 through its config
  const std::string half = fresh_dir("thalf");
  std::string half_cmd = base + half;
  half_cmd.replace(half_cmd.find("--steps 4000"), 12, "--steps 2000");
  ASSERT_EQ(run_vild(half_cmd).exit_code, 0);
  // a 2000-step run's latest checkpoint is at step 2000; continue it with more steps
  const auto r = run_vild("train --resume " + half + " --steps 4000 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(deterministic_rows(RunDir{half}.progress_csv()),
            deterministic_rows(RunDir{ref}.progress_csv()));
}

TEST(Train, AsyncEvaluationLogsTheSameRowsAndResumes) {
  // evaluation on a second thread (a frozen copy of the greedy policy) gives the same returns
  // as evaluating in place, for TRPO and SAC; a resumed async run continues exactly
  const std::string trpo =
      "train --env Pendulum-v0 --algo trpo --steps 4000 --seed 3 --eval-every 500 "
      "--eval-episodes 3 --checkpoint-every 1000 --checkpoint-interval-s 0 --quiet --threads 2 ";
  const std::string off = fresh_dir("async_off"), on = fresh_dir("async_on");
  ASSERT_EQ(run_vild(trpo + "--async-eval off --out " + off).exit_code, 0);
  const auto r = run_vild(trpo + "--async-eval on --out " + on);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto rows = deterministic_rows(RunDir{off}.progress_csv());
  ASSERT_EQ(rows.size(), 1u + 9u);
  EXPECT_EQ(deterministic_rows(RunDir{on}.progress_csv()), rows);
  // stopped at 2000 steps, resumed to 4000 (async all along)
  const std::string half = fresh_dir("async_half");
  std::string half_cmd = trpo + "--async-eval on --out " + half;
  half_cmd.replace(half_cmd.find("--steps 4000"), 12, "--steps 2000");
  ASSERT_EQ(run_vild(half_cmd).exit_code, 0);
  const double half_rl =
      read_json_file(RunDir{half}.summary_json()).at("time").at("rl_update_s").get<double>();
  ASSERT_EQ(run_vild("train --resume " + half + " --steps 4000 --quiet").exit_code, 0);
  EXPECT_EQ(deterministic_rows(RunDir{half}.progress_csv()), rows);
  // the time account: the asynchronous evaluation is off the loop's thread, in place it is not;
  // a resumed run keeps adding to the account of the first part
  const Json t_on = read_json_file(RunDir{on}.summary_json()).at("time");
  const Json t_off = read_json_file(RunDir{off}.summary_json()).at("time");
  EXPECT_EQ(t_on.at("off_thread"), Json::array({"evaluation"})) << t_on.dump();
  EXPECT_TRUE(t_on.contains("evaluation_wait_s")) << t_on.dump();
  EXPECT_FALSE(t_off.contains("off_thread")) << t_off.dump();
  EXPECT_FALSE(t_off.contains("evaluation_wait_s")) << t_off.dump();
  EXPECT_GT(read_json_file(RunDir{half}.summary_json()).at("time").at("rl_update_s").get<double>(),
            half_rl);

  const std::string sac_off = fresh_dir("async_soff"), sac_on = fresh_dir("async_son");
  ASSERT_EQ(run_vild(std::string(kSmallSac) + " --async-eval off --out " + sac_off).exit_code, 0);
  ASSERT_EQ(run_vild(std::string(kSmallSac) + " --async-eval on --out " + sac_on).exit_code, 0);
  EXPECT_EQ(deterministic_rows(RunDir{sac_on}.progress_csv()),
            deterministic_rows(RunDir{sac_off}.progress_csv()));
  EXPECT_EQ(read_json_file(RunDir{sac_on}.summary_json()).at("final_score").get<double>(),
            read_json_file(RunDir{sac_off}.summary_json()).at("final_score").get<double>());
}

TEST(Train, SacImprovesPendulum) {
  // seeded learning check: 10k steps of SAC with a short warm-up
  const std::string out = fresh_dir("learn");
  const auto r = run_vild(
      "train --env Pendulum-v0 --algo sac --steps 10000 --seed 1 --eval-every 1000 "
      "--sac.random-steps 1000 --quiet --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(RunDir{out}.progress_csv());
  std::string line;
  std::getline(in, line);
  std::vector<double> evals;
  while (std::getline(in, line)) evals.push_back(std::stod(line.substr(line.find(',', line.find(',') + 1) + 1)));
  ASSERT_GE(evals.size(), 10u);
  // random policy: about -1200; after 10k steps the last two evaluations are far better
  const double last = 0.5 * (evals[evals.size() - 1] + evals[evals.size() - 2]);
  std::cout << "SAC Pendulum-v0: first eval " << evals.front() << ", last two " << last << "\n";
  EXPECT_LT(evals.front(), -900);
  EXPECT_GT(last, -800);
}

TEST(Train, BadInputFailsClearly) {
  auto r = run_vild("train --env Pendulum-v0 --algo dqn --out /tmp/x");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--algo"), std::string::npos) << r.output;
  r = run_vild("train --env Pendulum-v0 --algo sac");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--out"), std::string::npos) << r.output;
  r = run_vild("train --env Nope-v1 --out /tmp/x");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("Nope-v1"), std::string::npos) << r.output;
  r = run_vild("train --resume /nonexistent/run --quiet");
  EXPECT_NE(r.exit_code, 0);
  r = run_vild("eval --checkpoint /nonexistent/run");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--checkpoint"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace vild
