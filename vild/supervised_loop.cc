#include "vild/supervised_loop.h"

#include <cmath>
#include <ctime>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <torch/serialize.h>

#include "envs/env_pool.h"
#include "vild/error.h"
#include "vild/logger.h"

namespace vild {

namespace {

// CPU seconds of the calling thread (the per-step cost on a shared machine, where wall time
// depends on the other processes)
double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace

struct SupervisedLoop::Impl : RunBody {
  SupervisedConfig cfg;
  SupervisedLearner& learner;
  std::vector<std::string> learner_columns;
  Metrics pretrain_metrics;  // of a fresh run's pretrain(), for the summary
  double last_mse = std::nan("");
  double update_s = 0;      // seconds in learner.update() in this process (not across resumes)
  double update_cpu_s = 0;  // the same in CPU seconds of this thread
  int64_t updates_here = 0;
  int64_t unstable_episodes = 0;
  std::unique_ptr<RunLoop> loop;

  Impl(SupervisedConfig c, SupervisedLearner& l, RunDir rd) : cfg(std::move(c)), learner(l) {
    VILD_CHECK(cfg.steps >= 0, "--steps must be >= 0, got ", cfg.steps);
    VILD_CHECK(cfg.eval_every >= 1, "--eval-every must be >= 1, got ", cfg.eval_every);
    if (cfg.checkpoint_every <= 0) cfg.checkpoint_every = 10 * cfg.eval_every;
    learner_columns = learner.progress_columns();
    loop = std::make_unique<RunLoop>(cfg, *this, std::move(rd));
  }

  std::string name() const override { return "supervised"; }

  std::vector<std::string> progress_columns() const override {
    std::vector<std::string> c = {"mse_train", "steps_per_s"};
    c.insert(c.end(), learner_columns.begin(), learner_columns.end());
    return c;
  }

  std::string progress_label() const override {
    return fmt::format("{} {}", cfg.method, cfg.env_id);
  }
  std::string progress_suffix() const override { return fmt::format(" | mse {:.4f}", last_mse); }

  void start_fresh() override {
    const double t0 = now_seconds();
    pretrain_metrics = learner.pretrain();
    time_account().add("pretrain", now_seconds() - t0);
  }

  int64_t advance(int64_t step, MetricAverager& metrics) override {
    const double t0 = now_seconds(), c0 = thread_cpu_seconds();
    const Metrics m = learner.update(step);
    metrics.add(m);
    update_cpu_s += thread_cpu_seconds() - c0;
    const double dt = now_seconds() - t0;
    update_s += dt;
    time_account().add("update", dt);
    time_account().add_metric_times("update", m);
    ++updates_here;
    return 1;
  }

  // captured: mse_train, the learner's values
  std::vector<double> capture(int64_t step) override {
    last_mse = learner.train_mse();
    VILD_CHECK(std::isfinite(last_mse), learner.name(), ": the training MSE is ", last_mse,
               " at step ", step, " (the regression diverged; try a smaller --bc.lr)");
    std::vector<double> c = {last_mse};
    const auto values = learner.progress_values();
    VILD_CHECK(values.size() == learner_columns.size(), learner.name(), " gave ", values.size(),
               " progress values for ", learner_columns.size(), " columns");
    c.insert(c.end(), values.begin(), values.end());
    return c;
  }

  Policy greedy(bool frozen) override {
    if (frozen) return learner.greedy_snapshot();
    return [this](const at::Tensor& obs) { return learner.act(obs); };
  }

  std::vector<double> progress_row(const std::vector<double>& captured, const EvalEpisodes&,
                                   double steps_per_s) const override {
    std::vector<double> row = {captured[0], steps_per_s};
    row.insert(row.end(), captured.begin() + 1, captured.end());
    return row;
  }

  CheckpointLayout checkpoint_layout() const override {
    return {"vild-supervised-checkpoint-1", "step", "method", learner.name()};
  }

  void save(torch::serialize::OutputArchive& ar, nlohmann::json& state, const std::string&,
            int64_t) override {
    torch::serialize::OutputArchive la;
    learner.save(la);
    ar.write("learner", la);
    state["env_id"] = cfg.env_id;
    state["method"] = learner.name();
  }

  void load(torch::serialize::InputArchive& ar, const nlohmann::json&,
            const std::string&) override {
    torch::serialize::InputArchive la;
    ar.read("learner", la);
    learner.load(la);
  }

  void summarise(Json& out, TrainSummary& sum) const override {
    out["updates"] = sum.steps;
    out["mse_train"] = last_mse;
    // the cost of one gradient step alone, and of one step including the evaluations
    const double here = static_cast<double>(updates_here);
    out["update_ms_per_step"] = updates_here > 0 ? 1000.0 * update_s / here : NAN;
    out["update_cpu_ms_per_step"] = updates_here > 0 ? 1000.0 * update_cpu_s / here : NAN;
    out["wall_ms_per_step"] =
        sum.steps > 0 ? 1000.0 * sum.wall_s / static_cast<double>(sum.steps) : NAN;
    for (const auto& [key, v] : pretrain_metrics) out[key] = v;
    const Json extra = parse_json(learner.summary_json(), "the learner's summary");
    if (extra.is_object()) out.update(extra);
  }
};

SupervisedLoop::SupervisedLoop(SupervisedConfig config, SupervisedLearner& learner, RunDir run_dir)
    : impl_(std::make_unique<Impl>(std::move(config), learner, std::move(run_dir))) {}

SupervisedLoop::~SupervisedLoop() = default;

TrainSummary SupervisedLoop::run(bool resume) { return impl_->loop->run(resume); }

}  // namespace vild
