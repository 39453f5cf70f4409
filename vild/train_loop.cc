#include "vild/train_loop.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>

#include <ATen/ATen.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <torch/serialize.h>

#include "envs/env_pool.h"
#include "envs/rng.h"
#include "vild/checkpoint_file.h"
#include "vild/error.h"
#include "vild/latent_contexts.h"
#include "vild/logger.h"
#include "vild/replay_buffer.h"
#include "vild/reward_learner.h"
#include "vild/rl_trainer.h"
#include "vild/seeding.h"
#include "vild/tensor_bridge.h"

namespace vild {

namespace {

// the learned reward's range on each RL batch, as the authors' logs record it (d_min, d_max;
// reference_results README): the trainer's rewards pass through unchanged
class RewardRange final : public RewardFunction {
 public:
  explicit RewardRange(RewardFunction& inner) : inner_(inner) {}
  at::Tensor reward(const TransitionBatch& batch) override {
    at::Tensor r = inner_.reward(batch);
    if (r.numel() > 0) {
      const auto [lo, hi] = at::aminmax(r);
      min_ = lo.item<double>();
      max_ = hi.item<double>();
    }
    return r;
  }
  void add_to(Metrics& m) const {
    m.emplace_back("reward/batch_min", min_);
    m.emplace_back("reward/batch_max", max_);
  }

 private:
  RewardFunction& inner_;
  double min_ = NAN, max_ = NAN;
};

}  // namespace

Metrics timed_reward_updates(RewardLearner& learner, RlTrainer& trainer, const TransitionBatch& agent,
                             int k, int64_t step, TimeAccount& times) {
  const double t0 = now_seconds();
  Metrics m;
  for (int j = 0; j < k; ++j) {
    m = learner.update(agent, trainer, step);
    times.add_metric_times("reward_update", m);
  }
  times.add("reward_update", now_seconds() - t0);
  return m;
}

Metrics off_policy_reward_and_rl_update(RlTrainer& trainer, RewardLearner& learner,
                                        const TransitionBatch& batch, int k, int64_t step,
                                        TimeAccount& times) {
  trainer.prepare_update_on(batch);  // its reward-free part beside the reward learner's
  const Metrics m = timed_reward_updates(learner, trainer, batch, k, step, times);
  RewardRange range(learner.reward_function());
  // the trainer's update of the batch with the learner's first part of its next update beside
  // it: rl_update counts this thread's time in the trainer's update (its start and the wait for
  // its end), reward_update the learner's part
  const double t0 = now_seconds();
  Metrics t;
  if (learner.prepares_next_update()) {
    PendingUpdate pending = trainer.start_update_on(batch, range);
    const double t1 = now_seconds();
    learner.prepare_next_update(trainer);
    const double t2 = now_seconds();
    t = pending.finish();
    times.add("reward_update", t2 - t1);
    times.add("rl_update", (t1 - t0) + (now_seconds() - t2));
  } else {
    t = trainer.update_on(batch, range);  // nothing to run beside it: on this thread's pool
    times.add("rl_update", now_seconds() - t0);
  }
  times.add_metric_times("rl_update", t);
  t.insert(t.end(), m.begin(), m.end());
  range.add_to(t);
  return t;
}

namespace {

// the body's scalars and random streams in the loop state (format vild-checkpoint-1)
struct EnvBodyState {
  std::string env_id, algo, method;
  int num_envs = 0;
  int64_t episodes = 0, updates = 0;
  std::string buffer_file;   // the buffer file the checkpoint refers to ("" = none)
  std::string pool_state;    // the training envs (EnvPool::save_state)
  std::string random_actions, buffer_rng;
  std::vector<double> recent_returns;  // training episodes since the last evaluation
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(EnvBodyState, env_id, algo, method, num_envs, episodes, updates,
                                   buffer_file, pool_state, random_actions, buffer_rng,
                                   recent_returns)

// per-env rows of the episode in progress (on-policy: added to the buffer when it ends)
struct EpisodeRows {
  std::vector<float> obs, act, reward, next_obs;
  std::vector<uint8_t> terminated, truncated;
  std::vector<int64_t> contexts;  // InfoGAIL's context of each row
  void clear() {
    obs.clear(), act.clear(), reward.clear(), next_obs.clear(), terminated.clear(),
        truncated.clear(), contexts.clear();
  }
  int64_t rows() const { return static_cast<int64_t>(reward.size()); }
};

template <typename T>
at::Tensor rows_tensor(const std::vector<T>& v, int64_t rows, std::vector<int64_t> shape,
                       at::ScalarType type) {
  shape.insert(shape.begin(), rows);
  if (rows == 0) return at::empty(shape, type);
  return at::from_blob(const_cast<T*>(v.data()), shape, type).clone();
}

template <typename T>
void read_rows(torch::serialize::InputArchive& ar, const std::string& key, std::vector<T>& v,
               at::ScalarType type) {
  at::Tensor t;
  ar.read(key, t);
  t = t.to(type).contiguous();
  v.assign(t.data_ptr<T>(), t.data_ptr<T>() + t.numel());
}

}  // namespace

struct TrainLoop::Impl : RunBody {
  TrainConfig cfg;
  RlTrainer& trainer;
  RewardLearner* learner;
  RunDir rd;
  std::unique_ptr<envs::EnvPool> pool;
  envs::EnvSpec spec;
  std::unique_ptr<ActionScaler> scaler;
  std::unique_ptr<LatentContexts> contexts;
  std::unique_ptr<ReplayBuffer> buffer;
  EnvReward env_reward;
  envs::NumpyRandom random_actions;
  std::vector<EpisodeRows> episode_rows;
  std::vector<float> obs_prev, act_stored, act_exec, next_obs_rows;
  std::vector<uint8_t> term_rows, trunc_rows;
  std::vector<std::string> learner_columns;
  int64_t episodes = 0, updates = 0;
  std::vector<double> recent_returns;  // training episodes since the last evaluation
  /// the buffer files the latest checkpoint refers to: on-policy one whole-buffer file
  /// (ReplayBuffer::save); off-policy the row files of ReplayBuffer::save_rows, oldest first, each
  /// checkpoint adding one with the rows since the last (a 1M-row Humanoid buffer is 3.1 GB:
  /// written whole at every checkpoint, it cost about 12% of the run, docs/training.md)
  std::vector<std::string> buffer_files;
  std::vector<int64_t> buffer_file_ends;  // off-policy: the row each file ends at (exclusive)
  /// the buffer files of the checkpoint before it (not known right after a resume)
  std::vector<std::string> previous_buffer_files;
  bool previous_buffer_files_known = false;
  /// off-policy, resumed from a checkpoint of one whole-buffer file: that file, which the latest
  /// checkpoint refers to until the next one is committed
  std::string whole_buffer_file;
  std::unique_ptr<RunLoop> loop;

  Impl(TrainConfig c, RlTrainer& t, RewardLearner* l, RunDir r)
      : cfg(std::move(c)), trainer(t), learner(l), rd(std::move(r)) {
    VILD_CHECK(cfg.steps >= 0, "--steps must be >= 0, got ", cfg.steps);
    VILD_CHECK(cfg.num_envs >= 1, "--num-envs must be >= 1, got ", cfg.num_envs);
    VILD_CHECK(cfg.eval_episodes >= 1, "--eval-episodes must be >= 1, got ", cfg.eval_episodes);
    if (cfg.eval_every <= 0) cfg.eval_every = std::max<int64_t>(1, cfg.steps / 1000);
    if (cfg.checkpoint_every <= 0) cfg.checkpoint_every = 10 * cfg.eval_every;
    envs::EnvPoolOptions po;
    po.num_envs = cfg.num_envs;
    po.num_threads = cfg.threads;
    po.seed = cfg.seed;
    pool = std::make_unique<envs::EnvPool>(cfg.env_id, po);
    spec = pool->spec();
    scaler = std::make_unique<ActionScaler>(spec);
    const int64_t capacity =
        trainer.on_policy() ? std::max<int64_t>(4 * trainer.batch_size(),
                                                trainer.batch_size() + 2 * cfg.num_envs *
                                                                           spec.max_episode_steps)
                            : cfg.replay_capacity;
    contexts = std::make_unique<LatentContexts>(learner ? learner->context_dim() : 0, cfg.num_envs,
                                                spec.obs_dim, cfg.seed);
    const bool with_contexts = contexts->num_contexts() > 0;
    buffer = std::make_unique<ReplayBuffer>(capacity, contexts->policy_obs_dim(), spec.act_dim,
                                            with_contexts);
    buffer->seed(derive_seed(cfg.seed, "replay-sampler"));
    random_actions.seed_gym(derive_seed(cfg.seed, "random-actions"));
    const size_t n = static_cast<size_t>(cfg.num_envs);
    episode_rows.resize(n);
    obs_prev.resize(n * spec.obs_dim);
    act_stored.resize(n * spec.act_dim);
    act_exec.resize(n * spec.act_dim);
    next_obs_rows.resize(n * spec.obs_dim);
    term_rows.resize(n);
    trunc_rows.resize(n);
    if (learner) learner_columns = learner->progress_columns();
    loop = std::make_unique<RunLoop>(cfg, *this, rd);
  }

  RewardFunction& reward_fn() { return learner ? learner->reward_function() : env_reward; }
  bool with_contexts() const { return contexts->num_contexts() > 0; }

  // ---- RunBody: identity, progress ----

  std::string name() const override { return trainer.name(); }

  std::vector<std::string> progress_columns() const override {
    std::vector<std::string> c = {"train_return_mean", "episodes", "updates", "steps_per_s",
                                  "entropy_coef"};
    for (int k = 0; k < contexts->num_contexts(); ++k) c.push_back(fmt::format("ctx_return_c{}", k));
    c.insert(c.end(), learner_columns.begin(), learner_columns.end());
    return c;
  }

  std::string progress_label() const override {
    return fmt::format("{} {} {}", cfg.method, trainer.name(), cfg.env_id);
  }

  // ---- RunBody: the steps ----

  void start_fresh() override {
    pool->reset();
    if (with_contexts())
      for (int i = 0; i < cfg.num_envs; ++i) contexts->draw(i);
    if (learner) {
      const double t0 = now_seconds();
      learner->pretrain();
      time_account().add("pretrain", now_seconds() - t0);
    }
  }

  int64_t advance(int64_t step, MetricAverager& metrics) override {
    collect_step(step);
    const int64_t made = pool->num_envs();
    maybe_update(step + made, metrics);
    return made;
  }

  // one pool step: act, execute, store
  void collect_step(int64_t step) {
    const int n = pool->num_envs(), obs_dim = spec.obs_dim, act_dim = spec.act_dim;
    std::memcpy(obs_prev.data(), pool->batch().obs.data(), sizeof(float) * obs_prev.size());
    const bool random = !trainer.on_policy() && step < cfg.random_steps;
    const double t_act = now_seconds();
    if (random) {
      for (auto& a : act_stored) a = static_cast<float>(random_actions.uniform(-1.0, 1.0));
    } else {
      at::Tensor obs = with_contexts()
                           ? view_rows(contexts->observations(obs_prev.data()), n,
                                       contexts->policy_obs_dim())
                           : view_rows(obs_prev.data(), n, obs_dim);
      at::Tensor act = trainer.act(obs, /*deterministic=*/false).contiguous();
      std::memcpy(act_stored.data(), act.data_ptr<float>(), sizeof(float) * act_stored.size());
    }
    std::memcpy(act_exec.data(), act_stored.data(), sizeof(float) * act_exec.size());
    if (learner) {
      at::Tensor exec = view_rows(act_exec.data(), n, act_dim);
      learner->perturb_executed_actions(exec);
    }
    scaler->apply(act_exec.data(), n);
    const double t_env = now_seconds();
    const auto& b = pool->step(act_exec.data());
    const double t_store = now_seconds();
    time_account().add("action_sampling", t_env - t_act);
    time_account().add("env_step", t_store - t_env);
    for (int i = 0; i < n; ++i) {
      const size_t o = static_cast<size_t>(i) * obs_dim;
      const float* next = b.done(i) ? &b.final_obs[o] : &b.obs[o];
      std::memcpy(&next_obs_rows[o], next, sizeof(float) * obs_dim);
      term_rows[i] = b.terminated[i] || (b.truncated[i] && !cfg.bootstrap_truncation);
      trunc_rows[i] = b.truncated[i] && cfg.bootstrap_truncation;
      if (b.done(i)) {
        ++episodes;
        recent_returns.push_back(b.episode_return[i]);
      }
    }
    // the stored rows: with InfoGAIL the episode's context is appended to obs and next_obs
    const float* obs_rows = obs_prev.data();
    const float* next_rows = next_obs_rows.data();
    const int64_t* row_contexts = nullptr;
    if (with_contexts()) {
      obs_rows = contexts->observations(obs_prev.data());
      next_rows = contexts->next_observations(next_obs_rows.data());
      row_contexts = contexts->contexts();
    }
    const int width = contexts->policy_obs_dim();
    if (trainer.on_policy()) {
      for (int i = 0; i < n; ++i) {
        EpisodeRows& s = episode_rows[i];
        const size_t oo = static_cast<size_t>(i) * width, ao = static_cast<size_t>(i) * act_dim;
        s.obs.insert(s.obs.end(), obs_rows + oo, obs_rows + oo + width);
        s.act.insert(s.act.end(), &act_stored[ao], &act_stored[ao] + act_dim);
        s.reward.push_back(b.reward[i]);
        s.next_obs.insert(s.next_obs.end(), next_rows + oo, next_rows + oo + width);
        s.terminated.push_back(term_rows[i]);
        s.truncated.push_back(trunc_rows[i]);
        if (with_contexts()) s.contexts.push_back(contexts->context(i));
        if (b.done(i)) {
          buffer->add(s.obs.data(), s.act.data(), s.reward.data(), s.next_obs.data(),
                      s.terminated.data(), s.truncated.data(),
                      with_contexts() ? s.contexts.data() : nullptr, s.rows());
          s.clear();
        }
      }
    } else {
      buffer->add(obs_rows, act_stored.data(), b.reward.data(), next_rows, term_rows.data(),
                  trunc_rows.data(), row_contexts, n);
    }
    // a new context for every env whose episode ended
    if (with_contexts())
      for (int i = 0; i < n; ++i)
        if (b.done(i)) contexts->draw(i);
    time_account().add("storing", now_seconds() - t_store);
  }

  // an RL update, timed with its parts
  template <typename F>
  Metrics rl_update(F&& update) {
    const double t0 = now_seconds();
    Metrics m = update();
    time_account().add("rl_update", now_seconds() - t0);
    time_account().add_metric_times("rl_update", m);
    return m;
  }

  TransitionBatch timed_batch(const std::function<TransitionBatch()>& get) {
    const double t0 = now_seconds();
    TransitionBatch b = get();
    time_account().add("buffer_sample", now_seconds() - t0);
    return b;
  }

  void maybe_update(int64_t step, MetricAverager& metrics) {
    if (trainer.on_policy()) {
      if (buffer->size() < trainer.batch_size()) return;
      if (learner) {
        const TransitionBatch all = timed_batch([&] { return buffer->all(); });
        Metrics m = timed_reward_updates(*learner, trainer, all, learner->updates_per_rl_update(true),
                                         step, time_account());
        RewardRange range(reward_fn());
        Metrics t = rl_update([&] { return trainer.update(*buffer, range); });
        t.insert(t.end(), m.begin(), m.end());
        range.add_to(t);
        metrics.add(t);
      } else {
        metrics.add(rl_update([&] { return trainer.update(*buffer, reward_fn()); }));
      }
      ++updates;
      buffer->clear();
    } else {
      if (step < cfg.update_after) return;
      for (int k = 0; k < pool->num_envs(); ++k) {
        if (learner) {
          // the reference relabels and trains on the same minibatch the reward learner used
          const TransitionBatch b =
              timed_batch([&] { return buffer->sample(trainer.batch_size()); });
          metrics.add(off_policy_reward_and_rl_update(trainer, *learner, b,
                                                      learner->updates_per_rl_update(false), step,
                                                      time_account()));
        } else {
          metrics.add(rl_update([&] { return trainer.update(*buffer, reward_fn()); }));
        }
        ++updates;
      }
    }
  }

  // ---- RunBody: evaluation (spec §2.6) ----

  std::vector<double> capture(int64_t /*step*/) override {
    double train_mean = NAN;
    if (!recent_returns.empty()) {
      double m = 0;
      for (double r : recent_returns) m += r;
      train_mean = m / static_cast<double>(recent_returns.size());
      recent_returns.clear();
    }
    std::vector<double> c = {train_mean, static_cast<double>(episodes),
                             static_cast<double>(updates), trainer.entropy_coef()};
    if (learner) {
      const auto values = learner->progress_values();
      VILD_CHECK(values.size() == learner_columns.size(), "reward learner gave ", values.size(),
                 " progress values for ", learner_columns.size(), " columns");
      c.insert(c.end(), values.begin(), values.end());
    }
    return c;
  }

  Policy greedy(bool frozen) override {
    if (frozen) return trainer.greedy_snapshot();
    return [this](const at::Tensor& obs) { return trainer.act(obs, /*deterministic=*/true); };
  }

  EvalEpisodes evaluate(envs::EnvPool& eval_pool, const ActionScaler& eval_scaler,
                        const Policy& policy, bool reseed) const override {
    if (with_contexts()) return contexts->evaluate(eval_pool, eval_scaler, policy, reseed);
    return RunBody::evaluate(eval_pool, eval_scaler, policy, reseed);
  }

  void on_evaluated(const EvalEpisodes& ep) override {
    if (with_contexts()) contexts->record(ep);
  }

  // captured: train_return_mean, episodes, updates, entropy_coef, the learner's values
  std::vector<double> progress_row(const std::vector<double>& captured, const EvalEpisodes& ep,
                                   double steps_per_s) const override {
    std::vector<double> row(captured.begin(), captured.begin() + 3);
    row.push_back(steps_per_s);
    row.push_back(captured[3]);
    row.insert(row.end(), ep.context_means.begin(), ep.context_means.end());
    row.insert(row.end(), captured.begin() + 4, captured.end());
    return row;
  }

  // ---- RunBody: checkpoints ----

  CheckpointLayout checkpoint_layout() const override {
    return {"vild-checkpoint-1", "total_step", "algo", trainer.name()};
  }

  void save(torch::serialize::OutputArchive& ar, nlohmann::json& state, const std::string& dir,
            int64_t step) override {
    const bool keep_buffer = trainer.on_policy() || cfg.save_buffer;
    std::vector<std::string> old_files = buffer_files;
    if (!whole_buffer_file.empty()) old_files.push_back(whole_buffer_file);
    whole_buffer_file.clear();
    const std::vector<std::string> older_files = previous_buffer_files;
    const bool older_known = previous_buffer_files_known;
    if (keep_buffer && trainer.on_policy()) {
      buffer_files = {fmt::format("buffer_{}.pt", step)};
      buffer->save(dir + "/" + buffer_files[0]);  // atomic (vild/atomic_file.h)
    } else if (keep_buffer) {
      // the rows since the last file (after a resume from a whole-buffer file: every stored row)
      const int64_t to = buffer->added();
      // (more rows than the capacity since the last file: from the oldest stored row; every
      // earlier file is then dropped below)
      const int64_t oldest = to - buffer->size();
      const int64_t from =
          buffer_file_ends.empty() ? oldest : std::max(buffer_file_ends.back(), oldest);
      if (to > from) {
        buffer_files.push_back(fmt::format("buffer_{}_{}.pt", from, to));
        buffer_file_ends.push_back(to);
        buffer->save_rows(dir + "/" + buffer_files.back(), from);  // atomic, checksummed
      }
      // files whose rows have all been overwritten are no longer needed
      size_t drop = 0;
      while (drop < buffer_file_ends.size() && buffer_file_ends[drop] <= to - buffer->capacity())
        ++drop;
      buffer_files.erase(buffer_files.begin(),
                         buffer_files.begin() + static_cast<std::ptrdiff_t>(drop));
      buffer_file_ends.erase(buffer_file_ends.begin(),
                             buffer_file_ends.begin() + static_cast<std::ptrdiff_t>(drop));
    }
    torch::serialize::OutputArchive tr;
    trainer.save(tr);
    ar.write("trainer", tr);
    if (learner) {
      torch::serialize::OutputArchive lr;
      learner->save(lr);
      ar.write("learner", lr);
    }
    const int width = contexts->policy_obs_dim();
    for (size_t i = 0; i < episode_rows.size(); ++i) {
      const EpisodeRows& s = episode_rows[i];
      const int64_t rows = s.rows();
      const std::string p = "stage" + std::to_string(i) + "_";
      ar.write(p + "obs", rows_tensor(s.obs, rows, {width}, at::kFloat));
      ar.write(p + "act", rows_tensor(s.act, rows, {spec.act_dim}, at::kFloat));
      ar.write(p + "reward", rows_tensor(s.reward, rows, {1}, at::kFloat));
      ar.write(p + "next_obs", rows_tensor(s.next_obs, rows, {width}, at::kFloat));
      if (with_contexts()) ar.write(p + "ids", rows_tensor(s.contexts, rows, {}, at::kLong));
      ar.write(p + "terminated", rows_tensor(s.terminated, rows, {}, at::kByte));
      ar.write(p + "truncated", rows_tensor(s.truncated, rows, {}, at::kByte));
    }
    EnvBodyState b;
    b.env_id = cfg.env_id, b.algo = trainer.name(), b.method = cfg.method;
    b.num_envs = cfg.num_envs, b.episodes = episodes, b.updates = updates;
    b.buffer_file = trainer.on_policy() && !buffer_files.empty() ? buffer_files[0] : "";
    b.pool_state = pool->save_state();
    b.random_actions = random_actions.to_string(), b.buffer_rng = buffer->rng_state();
    b.recent_returns = recent_returns;
    state.update(nlohmann::json(b));
    if (!trainer.on_policy() && keep_buffer) {
      state["buffer_row_files"] = buffer_files;
      state["buffer_row_file_ends"] = buffer_file_ends;
      state["buffer_rows_added"] = buffer->added();
    }
    contexts->save(state);
    // the latest and the previous checkpoint's buffer files stay (a corrupt latest falls back).
    // This runs before the checkpoint file is committed: until it is, latest.pt and previous.pt
    // still refer to old_files and older_files, so those stay too (a kill in between must leave
    // both checkpoints usable); with the older ones unknown (just resumed) nothing is removed
    previous_buffer_files = old_files;
    previous_buffer_files_known = true;
    if (keep_buffer && older_known) {
      std::vector<std::string> keep = buffer_files;
      keep.insert(keep.end(), old_files.begin(), old_files.end());
      keep.insert(keep.end(), older_files.begin(), older_files.end());
      remove_files_except(dir, "buffer_", keep);
    }
  }

  void load(torch::serialize::InputArchive& ar, const nlohmann::json& state,
            const std::string& dir) override {
    const EnvBodyState b = state.get<EnvBodyState>();
    torch::serialize::InputArchive tr;
    ar.read("trainer", tr);
    trainer.load(tr);
    if (learner) {
      torch::serialize::InputArchive lr;
      ar.read("learner", lr);
      learner->load(lr);
    }
    episodes = b.episodes, updates = b.updates;
    pool->load_state(b.pool_state);
    random_actions.from_string(b.random_actions);
    buffer_files.clear(), buffer_file_ends.clear();
    if (state.contains("buffer_row_files")) {
      buffer_files = state.at("buffer_row_files").get<std::vector<std::string>>();
      buffer_file_ends = state.at("buffer_row_file_ends").get<std::vector<int64_t>>();
      VILD_CHECK(buffer_files.size() == buffer_file_ends.size(), "checkpoint in '", dir,
                 "': ", buffer_files.size(), " replay-buffer files but ", buffer_file_ends.size(),
                 " row counts (a corrupt checkpoint: resume from previous.pt)");
      std::vector<std::string> paths;
      for (const auto& f : buffer_files) paths.push_back(dir + "/" + f);
      buffer->load_rows(paths, state.at("buffer_rows_added").get<int64_t>());
    } else if (!b.buffer_file.empty()) {
      // a whole-buffer file (on-policy runs, and off-policy checkpoints before the row files)
      buffer->load(dir + "/" + b.buffer_file);
      if (trainer.on_policy())
        buffer_files = {b.buffer_file};
      else
        whole_buffer_file = b.buffer_file;  // the next save writes every stored row
    }
    previous_buffer_files.clear();
    previous_buffer_files_known = false;
    buffer->set_rng_state(b.buffer_rng);
    recent_returns = b.recent_returns;
    contexts->load(state, dir + "/latest.pt");
    for (size_t i = 0; i < episode_rows.size(); ++i) {
      EpisodeRows& s = episode_rows[i];
      s.clear();
      const std::string p = "stage" + std::to_string(i) + "_";
      read_rows(ar, p + "obs", s.obs, at::kFloat);
      read_rows(ar, p + "act", s.act, at::kFloat);
      read_rows(ar, p + "reward", s.reward, at::kFloat);
      read_rows(ar, p + "next_obs", s.next_obs, at::kFloat);
      read_rows(ar, p + "terminated", s.terminated, at::kByte);
      read_rows(ar, p + "truncated", s.truncated, at::kByte);
      if (with_contexts()) read_rows(ar, p + "ids", s.contexts, at::kLong);
    }
  }

  // ---- RunBody: summary ----

  void summarise(Json& out, TrainSummary& sum) const override {
    sum.episodes = episodes;
    out["episodes"] = episodes;
    out["updates"] = updates;
    out["unstable_episodes"] = pool->unstable_count();
    contexts->summarise(out, cfg.final_window);
    if (learner) {
      const Json extra = parse_json(learner->summary_json(), "the reward learner's summary");
      if (extra.is_object()) out.update(extra);
    }
  }
};

TrainLoop::TrainLoop(TrainConfig config, RlTrainer& trainer, RewardLearner* learner, RunDir run_dir)
    : impl_(std::make_unique<Impl>(std::move(config), trainer, learner, std::move(run_dir))) {}

TrainLoop::~TrainLoop() = default;

TrainSummary TrainLoop::run(bool resume) { return impl_->loop->run(resume); }

}  // namespace vild
