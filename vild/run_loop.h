// vild/run_loop.h: what every run shares (`vild train` and `vild bc`): the step and evaluation
// schedule, asynchronous evaluation, checkpoints and exact resume, metric averaging, progress.csv,
// metrics.csv and summary.json. What differs between runs sits behind RunBody: the env-stepping
// body of RL and the reward-learning methods (vild/train_loop.h) and the supervised body of the
// BC family (vild/supervised_loop.h).
//
// The schedule, for a step counter t that the body advances (env steps or gradient steps):
//   - at t = 0, E, 2E, ... (before that step's work, so t = 0 evaluates the untrained policy) an
//     evaluation is launched: M greedy episodes on separate evaluation envs, seeded
//     derive_seed(seed, "eval-envs") and reseeded once, then continuing their random streams (as
//     the reference's test env). In place, or with async_eval on a second thread from a frozen
//     copy of the policy while the body goes on (the same returns; the next evaluation, a
//     checkpoint and the end wait for it). Its progress.csv row is written when its episodes end.
//   - at t = C, 2C, ... (C default 10 E, the reference's model-save interval) a checkpoint, at most
//     one per checkpoint_min_interval_s wall seconds; the last one is always written.
//   - the body's update metrics are averaged between two evaluations (metrics.csv).
//   - summary.json: final_score = the mean of the last W evaluations, the body's entries, and
//     "time": the wall seconds of each part of the run (RunBody::time_account()).
//
// progress.csv columns: step, wall_s, eval_return_mean, eval_return_se, eval_return_min,
// eval_return_max (the contract of every run), then RunBody::progress_columns().
#pragma once

#include <ATen/core/Tensor.h>
#include <nlohmann/json_fwd.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "vild/json_io.h"
#include "vild/metrics.h"
#include "vild/run_dir.h"
#include "vild/time_account.h"

namespace torch::serialize {
class OutputArchive;
class InputArchive;
}  // namespace torch::serialize

namespace vild {

namespace envs {
class EnvPool;
}  // namespace envs

class ActionScaler;

/// the options every run has (TrainConfig and SupervisedConfig add theirs)
struct RunConfig {
  std::string env_id;
  int64_t steps = 1000000;  // steps of the body (env steps, gradient steps)
  uint64_t seed = 1;
  int threads = 1;  // env pool threads
  /// evaluate on a second thread while training goes on (the same episodes and returns: a frozen
  /// copy of the greedy policy on the separate evaluation envs); -1 = when threads >= 2
  int async_eval = -1;
  int64_t eval_every = 0;        // E (the body may give a default for 0)
  int eval_episodes = 10;        // M
  int final_window = 100;        // W: final score = mean of the last W evaluations
  int64_t checkpoint_every = 0;  // C; 0 = 10 E (the reference's model-save interval)
  /// and at most one checkpoint per this many wall seconds (the last one is always written)
  double checkpoint_min_interval_s = 60.0;
  bool progress = true;       // live progress line on stderr
  std::string method = "rl";  // for the summary: "rl", "vild", "gail", "bc", ...
  Json extra_summary;         // merged into summary.json (the resolved config, data info...)
};

struct EvalResult {
  int64_t step = 0;
  double mean = 0, se = 0, min = 0, max = 0;
  std::vector<double> returns;
  /// per episode, where the evaluation recorded them (evaluate_greedy): its length in steps and
  /// whether the time limit ended it (1) rather than the env (0); empty otherwise
  std::vector<int32_t> lengths;
  std::vector<uint8_t> truncated;
};

struct TrainSummary {
  double final_score = 0;
  int64_t steps = 0;
  double wall_s = 0;
  int64_t episodes = 0;
  std::vector<EvalResult> evals;
  /// where wall_s went (vild/time_account.h); `time_off_thread` names the parts that ran on a
  /// thread of their own (the asynchronous evaluation), which overlap the others
  TimeAccount::Parts time;
  std::vector<std::string> time_off_thread;
};

/// mean, standard error (population std / sqrt(M), as the reference), min and max of returns
EvalResult summarise_returns(int64_t step, std::vector<double> returns);

/// averages named metrics over the updates between two rows of metrics.csv; the columns are
/// fixed by the first non-empty Metrics, differently shaped ones are skipped
class MetricAverager {
 public:
  void add(const Metrics& m);
  int64_t count() const { return count_; }
  const std::vector<std::string>& names() const { return names_; }
  /// the averages since the last take(), then starts over
  std::vector<double> take();

 private:
  std::vector<std::string> names_;
  std::vector<double> sums_;
  int64_t count_ = 0;
};

/// the returns of one evaluation's episodes (with latent contexts: M per context, context-major,
/// and each context's mean)
struct EvalEpisodes {
  std::vector<double> returns;
  std::vector<double> context_means;
};

/// the part of a run that differs between RL/IRL and the BC family
class RunBody {
 public:
  using Policy = std::function<at::Tensor(const at::Tensor&)>;
  virtual ~RunBody() = default;

  /// summary.json's "algo" and the checkpoint's identity check (trainer name, "supervised")
  virtual std::string name() const = 0;
  /// progress.csv columns after eval_return_max
  virtual std::vector<std::string> progress_columns() const = 0;
  /// "method algo env" of the live progress line, and what follows its eval return
  virtual std::string progress_label() const = 0;
  virtual std::string progress_suffix() const { return ""; }

  /// before step 0 of a fresh run (env reset, pre-training)
  virtual void start_fresh() = 0;
  /// the work of one step from `step` on (collect and update, or one gradient step); each
  /// update's metrics go to `metrics`; returns the steps made (>= 1)
  virtual int64_t advance(int64_t step, MetricAverager& metrics) = 0;

  /// what an evaluation's row records besides its returns, taken when it is launched at `step`
  /// (in the order progress_row wants them back)
  virtual std::vector<double> capture(int64_t step) = 0;
  /// the greedy policy: a frozen copy another thread may run while advance() goes on when
  /// `frozen` (empty if not supported), else the live one
  virtual Policy greedy(bool frozen) = 0;
  /// one evaluation's episodes on `pool` (runs on the evaluation thread with a frozen policy)
  virtual EvalEpisodes evaluate(envs::EnvPool& pool, const ActionScaler& scaler,
                                const Policy& policy, bool reseed) const;
  /// an evaluation is recorded (in order, on the loop's thread)
  virtual void on_evaluated(const EvalEpisodes& /*episodes*/) {}
  /// the values of progress_columns() for an evaluation: `captured` from capture(), its
  /// episodes and steps_per_s (the row's step / its wall time)
  virtual std::vector<double> progress_row(const std::vector<double>& captured,
                                           const EvalEpisodes& episodes,
                                           double steps_per_s) const = 0;

  /// how the body's checkpoints are laid out: the loop state's format tag, the key of its step
  /// counter (the version-1 layouts name it differently) and the identity entry beside "env_id"
  /// that save() writes ({"algo", trainer name} or {"method", learner name}); the loop refuses a
  /// checkpoint of another format or whose entries differ
  struct CheckpointLayout {
    std::string format, step_key, identity_key, identity;
  };
  virtual CheckpointLayout checkpoint_layout() const = 0;
  /// the body's nets, optimisers and tensors into `archive`, its scalars and random streams into
  /// the loop state `state`, at `step`; `dir` is the checkpoints directory (side files such as the
  /// replay buffer)
  virtual void save(torch::serialize::OutputArchive& archive, nlohmann::json& state,
                    const std::string& dir, int64_t step) = 0;
  virtual void load(torch::serialize::InputArchive& archive, const nlohmann::json& state,
                    const std::string& dir) = 0;

  /// the body's entries of summary.json and TrainSummary
  virtual void summarise(Json& summary, TrainSummary& sum) const = 0;

  /// where the run's time went: the body adds its parts (env stepping, action sampling, the
  /// updates and their parts), the loop its own (evaluation, checkpoints, logging); the loop
  /// keeps the account in its checkpoints and writes it to summary.json's "time"
  TimeAccount& time_account() { return time_account_; }
  const TimeAccount& time_account() const { return time_account_; }

 private:
  TimeAccount time_account_;
};

class RunLoop {
 public:
  /// `cfg.eval_every` and `cfg.checkpoint_every` must be resolved (>= 1)
  RunLoop(RunConfig cfg, RunBody& body, RunDir run_dir);
  ~RunLoop();

  /// runs to cfg.steps; with resume, continues from run_dir's latest checkpoint
  TrainSummary run(bool resume);

  /// the checkpoint of the current state into `archive` (no file I/O except the body's side
  /// files in `dir`), and back
  void save_state(torch::serialize::OutputArchive& archive);
  void load_state(torch::serialize::InputArchive& archive, const std::string& source);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vild
