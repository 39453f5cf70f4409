#include "vild/run_loop.h"

#include <algorithm>
#include <cmath>
#include <fstream>

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <torch/serialize.h>

#include "envs/env_pool.h"
#include "vild/background_task.h"
#include "vild/blas_info.h"
#include "vild/checkpoint_file.h"
#include "vild/error.h"
#include "vild/greedy_eval.h"
#include "vild/logger.h"
#include "vild/seeding.h"
#include "vild/stats.h"
#include "vild/stop_signal.h"

namespace vild {

EvalResult summarise_returns(int64_t step, std::vector<double> returns) {
  VILD_CHECK(!returns.empty(), "summarise_returns: no returns");
  EvalResult e;
  e.step = step;
  const double n = static_cast<double>(returns.size());
  double sum = 0;
  for (double r : returns) sum += r;
  e.mean = sum / n;
  double sq = 0;
  for (double r : returns) sq += (r - e.mean) * (r - e.mean);
  e.se = std::sqrt(sq / n) / std::sqrt(n);  // np.std (population) / sqrt(M), as the reference
  e.min = *std::min_element(returns.begin(), returns.end());
  e.max = *std::max_element(returns.begin(), returns.end());
  e.returns = std::move(returns);
  return e;
}

void MetricAverager::add(const Metrics& m) {
  if (names_.empty() && !m.empty()) {
    for (const auto& kv : m) names_.push_back(kv.first);
    sums_.assign(names_.size(), 0.0);
  }
  if (m.size() != names_.size()) return;  // a differently shaped update (skip it)
  for (size_t i = 0; i < m.size(); ++i)
    if (m[i].first != names_[i]) return;
  for (size_t i = 0; i < m.size(); ++i) sums_[i] += m[i].second;
  ++count_;
}

std::vector<double> MetricAverager::take() {
  std::vector<double> avg;
  for (double v : sums_) avg.push_back(count_ > 0 ? v / static_cast<double>(count_) : NAN);
  std::fill(sums_.begin(), sums_.end(), 0.0);
  count_ = 0;
  return avg;
}

EvalEpisodes RunBody::evaluate(envs::EnvPool& pool, const ActionScaler& scaler,
                               const Policy& policy, bool reseed) const {
  EvalEpisodes ep;
  ep.returns = run_greedy_episodes(pool, policy, scaler, reseed);
  return ep;
}

namespace {

// the evaluations as checkpoints keep them (without their returns)
struct SavedEval {
  int64_t step = 0;
  double mean = 0, se = 0, min = 0, max = 0;
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(SavedEval, step, mean, se, min, max)

// what the loop itself resumes from; the body's entries sit beside these in the same object
struct LoopState {
  int64_t step = 0, next_eval = 0, next_ckpt = 0;
  double wall_s = 0;
  bool evals_done_reseed = false;   // the eval envs are seeded once, then continue their streams
  std::vector<std::string> eval_rngs;  // the evaluation envs' random streams
  std::vector<SavedEval> evals;
  TimeAccount::Parts time;  // (absent in checkpoints before the time breakdown)

  void to_json(nlohmann::json& j, const std::string& step_key) const {
    j[step_key] = step;
    j["next_eval"] = next_eval;
    j["next_ckpt"] = next_ckpt;
    j["wall_s"] = wall_s;
    j["evals_done_reseed"] = evals_done_reseed;
    j["eval_rngs"] = eval_rngs;
    j["evals"] = evals;
    j["time"] = time;
  }
  void from_json(const nlohmann::json& j, const std::string& step_key) {
    j.at(step_key).get_to(step);
    j.at("next_eval").get_to(next_eval);
    j.at("next_ckpt").get_to(next_ckpt);
    j.at("wall_s").get_to(wall_s);
    j.at("evals_done_reseed").get_to(evals_done_reseed);
    j.at("eval_rngs").get_to(eval_rngs);
    j.at("evals").get_to(evals);
    if (j.contains("time")) j.at("time").get_to(time);
  }
};

double last_csv_step(const std::string& path) {
  if (!file_exists(path)) return -1;
  std::ifstream in(path);
  std::string line, last;
  std::getline(in, line);  // header
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last.empty() ? -1 : std::strtod(last.c_str(), nullptr);
}

}  // namespace

struct RunLoop::Impl {
  RunConfig cfg;
  RunBody& body;
  RunDir rd;
  std::unique_ptr<envs::EnvPool> eval_pool;
  std::unique_ptr<ActionScaler> scaler;
  bool async_eval = false;

  int64_t step = 0, next_eval = 0, next_ckpt = 0;
  double wall_offset = 0, t_start = 0, last_ckpt_time = -1e18, last_logged_step = -1;
  bool evals_done_reseed = false;
  bool resumed = false;
  std::vector<EvalResult> evals;
  std::unique_ptr<CsvLogger> csv, metrics_csv;
  MetricAverager metrics;

  // an evaluation launched at its step, logged when its episodes are done
  struct PendingEval {
    int64_t step = 0;
    double wall = 0;
    std::vector<double> captured;  // body.capture() at the step
    EvalEpisodes episodes;         // filled by the episodes
    double eval_s = 0;             // their wall time
  };
  std::unique_ptr<PendingEval> pending;
  // async evaluation (after `pending`: it goes first, joining), on the cycles the update threads
  // leave idle: it never takes a core from the loop's critical path
  BackgroundTask eval_task{BackgroundTask::Priority::kIdle};

  Impl(RunConfig c, RunBody& b, RunDir r) : cfg(std::move(c)), body(b), rd(std::move(r)) {
    VILD_CHECK(cfg.eval_every >= 1, "--eval-every must be >= 1, got ", cfg.eval_every);
    VILD_CHECK(cfg.checkpoint_every >= 1, "--checkpoint-every must be >= 1, got ",
               cfg.checkpoint_every);
    VILD_CHECK(cfg.eval_episodes >= 1, "--eval-episodes must be >= 1, got ", cfg.eval_episodes);
    async_eval = cfg.async_eval == 1 || (cfg.async_eval < 0 && cfg.threads >= 2);
    envs::EnvPoolOptions eo;
    eo.num_envs = cfg.eval_episodes;
    // the asynchronous evaluation's pool threads run at its thread's SCHED_IDLE while the loop
    // trains, and on both cores once the loop waits for it (envs::ThreadPool)
    eo.num_threads = cfg.threads;
    eo.seed = derive_seed(cfg.seed, "eval-envs");
    eval_pool = std::make_unique<envs::EnvPool>(cfg.env_id, eo);
    scaler = std::make_unique<ActionScaler>(eval_pool->spec());
  }

  double wall() const { return wall_offset + (now_seconds() - t_start); }

  std::vector<std::string> columns() const {
    std::vector<std::string> c = {"step",           "wall_s",          "eval_return_mean",
                                  "eval_return_se", "eval_return_min", "eval_return_max"};
    const auto more = body.progress_columns();
    c.insert(c.end(), more.begin(), more.end());
    return c;
  }

  void write_metrics_row() {
    if (metrics.count() == 0) return;
    if (!metrics_csv) {
      std::vector<std::string> cols = {"step", "updates_averaged"};
      cols.insert(cols.end(), metrics.names().begin(), metrics.names().end());
      metrics_csv = std::make_unique<CsvLogger>(rd.root + "/metrics.csv", cols, resumed);
    }
    std::vector<double> row = {static_cast<double>(step), static_cast<double>(metrics.count())};
    const auto avg = metrics.take();
    row.insert(row.end(), avg.begin(), avg.end());
    const double t0 = now_seconds();
    metrics_csv->write(row);
    time().add("logging", now_seconds() - t0);
  }

  TimeAccount& time() { return body.time_account(); }
  // the asynchronous evaluation runs beside the loop: its time overlaps the other parts
  std::vector<std::string> off_thread() const {
    return async_eval ? std::vector<std::string>{"evaluation"} : std::vector<std::string>{};
  }

  // ---- evaluation ----

  void launch_eval() {
    finish_eval();  // the eval envs' streams run one evaluation after the other
    auto pe = std::make_unique<PendingEval>();
    pe->step = step;
    pe->wall = wall();
    pe->captured = body.capture(step);
    if (static_cast<double>(step) > last_logged_step) write_metrics_row();
    const bool reseed = !evals_done_reseed;
    evals_done_reseed = true;
    RunBody::Policy policy = async_eval ? body.greedy(/*frozen=*/true) : RunBody::Policy{};
    const bool on_thread = static_cast<bool>(policy);
    if (!on_thread) policy = body.greedy(/*frozen=*/false);
    PendingEval* raw = pe.get();
    pending = std::move(pe);
    eval_task.run(
        [this, raw, policy = std::move(policy), reseed] {
          const double t0 = now_seconds();
          raw->episodes = body.evaluate(*eval_pool, *scaler, policy, reseed);
          raw->eval_s = now_seconds() - t0;
        },
        on_thread);
    if (!on_thread) finish_eval();
  }

  // waits for the pending evaluation, records it and writes its progress row
  void finish_eval() {
    if (!pending) return;
    std::unique_ptr<PendingEval> pe = std::move(pending);
    const double t_wait = now_seconds();
    eval_task.wait();
    time().add("evaluation", pe->eval_s);
    if (async_eval) time().add("evaluation_wait", now_seconds() - t_wait);
    body.on_evaluated(pe->episodes);
    evals.push_back(summarise_returns(pe->step, pe->episodes.returns));
    const auto& e = evals.back();
    if (static_cast<double>(pe->step) > last_logged_step) {
      const double w = pe->wall + pe->eval_s;
      std::vector<double> row = {static_cast<double>(pe->step), w, e.mean, e.se, e.min, e.max};
      const auto more = body.progress_row(pe->captured, pe->episodes,
                                          w > 0 ? static_cast<double>(pe->step) / w : 0.0);
      row.insert(row.end(), more.begin(), more.end());
      const double t0 = now_seconds();
      csv->write(row);
      time().add("logging", now_seconds() - t0);
      last_logged_step = static_cast<double>(pe->step);
    }
  }

  void progress_line(ProgressLine& line) {
    const double t0 = now_seconds();
    struct AddOnExit {
      TimeAccount& acc;
      double t0;
      ~AddOnExit() { acc.add("logging", now_seconds() - t0); }
    } add_on_exit{time(), t0};
    const double w = wall();
    const double rate = step > 0 ? static_cast<double>(step) / std::max(w, 1e-9) : 0;
    const double eta = rate > 0 ? static_cast<double>(cfg.steps - step) / rate : NAN;
    line.update(fmt::format("{} | step {}/{} ({:.0f}%) | {:.0f} steps/s | ETA {} | eval {:.1f}{}",
                            body.progress_label(), step, cfg.steps,
                            100.0 * static_cast<double>(step) /
                                static_cast<double>(std::max<int64_t>(1, cfg.steps)),
                            rate, format_duration(eta), evals.empty() ? NAN : evals.back().mean,
                            body.progress_suffix()));
  }

  // ---- checkpoints ----

  void save_state(torch::serialize::OutputArchive& ar) {
    finish_eval();  // the checkpoint holds every evaluation up to its step and the eval envs' state
    nlohmann::json j = nlohmann::json::object();
    j["format"] = body.checkpoint_layout().format;
    body.save(ar, j, rd.checkpoints(), step);
    LoopState s;
    s.step = step;
    s.next_eval = next_eval;
    s.next_ckpt = next_ckpt;
    s.wall_s = wall();
    s.evals_done_reseed = evals_done_reseed;
    for (int i = 0; i < eval_pool->num_envs(); ++i)
      s.eval_rngs.push_back(eval_pool->env(i).rng().to_string());
    for (const auto& e : evals) s.evals.push_back({e.step, e.mean, e.se, e.min, e.max});
    s.time = time().parts();
    s.to_json(j, body.checkpoint_layout().step_key);
    ar.write("loop_state", c10::IValue(j.dump()));
    auto gen = at::detail::getDefaultCPUGenerator();
    std::lock_guard<std::mutex> lock(gen.mutex());
    ar.write("torch_rng", gen.get_state());
  }

  void load_state(torch::serialize::InputArchive& ar, const std::string& path) {
    c10::IValue state_iv;
    ar.read("loop_state", state_iv);
    const nlohmann::json j = nlohmann::json::parse(state_iv.toStringRef());
    const std::string format = j.value("format", std::string("(none)"));
    const RunBody::CheckpointLayout layout = body.checkpoint_layout();
    VILD_CHECK(format == layout.format, "checkpoint '", path, "' has the format '", format,
               "', this build reads '", layout.format,
               "' (a checkpoint of another command or of an incompatible vild version)");
    const std::string got_env = j.value("env_id", std::string("?"));
    const std::string got = j.value(layout.identity_key, std::string("?"));
    VILD_CHECK(got_env == cfg.env_id && got == layout.identity, "checkpoint '", path, "' is for ",
               got_env, "/", got, ", not ", cfg.env_id, "/", layout.identity);
    body.load(ar, j, rd.checkpoints());
    {
      at::Tensor rng;
      ar.read("torch_rng", rng);
      auto gen = at::detail::getDefaultCPUGenerator();
      std::lock_guard<std::mutex> lock(gen.mutex());
      gen.set_state(rng);
    }
    LoopState s;
    s.from_json(j, layout.step_key);
    step = s.step;
    next_eval = s.next_eval;
    next_ckpt = s.next_ckpt;
    wall_offset = s.wall_s;
    evals_done_reseed = s.evals_done_reseed;
    for (int i = 0; i < eval_pool->num_envs() && i < static_cast<int>(s.eval_rngs.size()); ++i)
      eval_pool->env(i).rng().from_string(s.eval_rngs[static_cast<size_t>(i)]);
    time().set(s.time);
    evals.clear();
    for (const auto& e : s.evals) {
      EvalResult r;
      r.step = e.step, r.mean = e.mean, r.se = e.se, r.min = e.min, r.max = e.max;
      evals.push_back(r);
    }
  }

  void write_checkpoint() {
    finish_eval();  // (waiting for the evaluation is its own part of the time)
    const double t0 = now_seconds();
    torch::serialize::OutputArchive ar;
    save_state(ar);
    save_checkpoint_file(ar, rd.latest_checkpoint(), /*keep_previous=*/true);
    time().add("checkpoint", now_seconds() - t0);
  }

  void read_checkpoint() {
    VILD_CHECK(file_exists(rd.latest_checkpoint()) ||
                   file_exists(previous_checkpoint_path(rd.latest_checkpoint())),
               "--resume: no checkpoint at '", rd.latest_checkpoint(),
               "' (the run has not saved one yet; start it again without --resume)");
    torch::serialize::InputArchive ar;
    const std::string path = load_checkpoint_with_fallback(ar, rd.latest_checkpoint());
    try {
      load_state(ar, path);
    } catch (const nlohmann::json::exception& e) {
      throw Error("--resume: the loop state of checkpoint '" + path + "' is incomplete (" +
                  e.what() + "); it was not written by this version's `vild train` / `vild bc`");
    }
  }

  TrainSummary run(bool resume) {
    rd.create();
    StopSignalScope stop_scope;  // Ctrl-C / SIGTERM: checkpoint at the next step, then Interrupted
    resumed = resume;
    t_start = now_seconds();  // wall_s counts q_psi's pre-training and the checkpoint's loading
    if (resume) {
      read_checkpoint();
      last_logged_step = last_csv_step(rd.progress_csv());
    } else {
      body.start_fresh();
    }
    csv = std::make_unique<CsvLogger>(rd.progress_csv(), columns(), resume);
    ProgressLine line(cfg.progress);
    double last_line = -1;
    for (;;) {
      if (stop_requested()) {
        line.finish();
        write_checkpoint();
        const std::string command = body.name() == "supervised" ? "vild bc" : "vild train";
        throw Interrupted(stop_signal(), interrupted_message(stop_signal(), step,
                                                             rd.latest_checkpoint(),
                                                             command + " --resume " + rd.root));
      }
      if (step >= next_eval) {
        launch_eval();
        next_eval += cfg.eval_every;
        while (next_eval <= step) next_eval += cfg.eval_every;
      }
      if (step >= cfg.steps) break;
      if (step >= next_ckpt) {
        if (step > 0 && now_seconds() - last_ckpt_time >= cfg.checkpoint_min_interval_s) {
          write_checkpoint();
          last_ckpt_time = now_seconds();
        }
        next_ckpt += cfg.checkpoint_every;
        while (next_ckpt <= step) next_ckpt += cfg.checkpoint_every;
      }
      const int64_t made = body.advance(step, metrics);
      VILD_CHECK(made >= 1, body.name(), " made ", made, " steps, expected >= 1");
      step += made;
      const double t = now_seconds();
      if (t - last_line > 0.5) {
        progress_line(line);
        last_line = t;
      }
    }
    finish_eval();
    progress_line(line);
    line.finish();
    write_checkpoint();
    return summarise();
  }

  TrainSummary summarise() {
    TrainSummary sum;
    sum.steps = step;
    sum.wall_s = wall();
    sum.evals = evals;
    sum.time = time().ordered();
    sum.time_off_thread = off_thread();
    const size_t k = std::min(evals.size(), static_cast<size_t>(std::max(1, cfg.final_window)));
    std::vector<double> means;
    for (const auto& e : evals) means.push_back(e.mean);
    sum.final_score = mean_of_last(means, k);

    Json out = Json::object();
    out["final_score"] = sum.final_score;
    out["final_window"] = static_cast<int64_t>(k);
    out["steps"] = sum.steps;
    out["wall_s"] = sum.wall_s;
    out["env_id"] = cfg.env_id;
    out["algo"] = body.name();
    out["method"] = cfg.method;
    out["seed"] = cfg.seed;
    out["last_eval_return_mean"] = evals.empty() ? NAN : evals.back().mean;
    // episodes ended by an unstable simulation (the env body counts its training envs instead)
    out["unstable_episodes"] = eval_pool->unstable_count();
    out["blas"] = blas_description();  // the kernels the wall times were taken with
    body.summarise(out, sum);
    // wall seconds per part ("rl_update.cg_s" is a part of "rl_update_s"); "other_s" is the
    // loop thread's time that no part accounts for
    Json t = Json::object();
    for (const auto& [part, seconds] : sum.time) t[part + "_s"] = seconds;
    t["other_s"] = sum.wall_s - time().top_level_sum(sum.time_off_thread);
    if (!sum.time_off_thread.empty()) t["off_thread"] = sum.time_off_thread;
    out["time"] = t;
    if (cfg.extra_summary.is_object()) out.update(cfg.extra_summary);
    atomic_write_file(rd.summary_json(), dump_json(out, 2) + "\n");
    return sum;
  }
};

RunLoop::RunLoop(RunConfig cfg, RunBody& body, RunDir run_dir)
    : impl_(std::make_unique<Impl>(std::move(cfg), body, std::move(run_dir))) {}

RunLoop::~RunLoop() = default;

TrainSummary RunLoop::run(bool resume) { return impl_->run(resume); }

void RunLoop::save_state(torch::serialize::OutputArchive& archive) { impl_->save_state(archive); }

void RunLoop::load_state(torch::serialize::InputArchive& archive, const std::string& source) {
  impl_->load_state(archive, source);
}

}  // namespace vild
