// algorithms/rl/sac.h: SAC as in the reference (spec §3.4, and the deviations listed in §10.6):
// twin Q + target critic, a soft-updated *target actor* for the next actions, actor loss on Q1
// only, antithetic noise doubling the critic/actor batches, a 0.001 mean/log-std penalty and a
// learned temperature (log alpha starts at 0, target entropy -d_a).
#pragma once

#include <ATen/core/Generator.h>
#include <ATen/core/Tensor.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "nets/tanh_gaussian_policy.h"
#include "nets/twin_q.h"
#include "vild/rl_trainer.h"
#include "vild/task_pool.h"

namespace torch::optim {
class Adam;
}  // namespace torch::optim

namespace CLI {
class App;
}  // namespace CLI

namespace vild::algo {

struct SacConfig {
  std::vector<int64_t> hidden = {100, 100};
  nets::Activation activation = nets::Activation::kRelu;  // spec §0.1: SAC -> relu
  double gamma = 0.99;
  double tau = 0.005;        // tau_soft: target <- (1 - tau) target + tau online
  int64_t batch_size = 256;  // rows sampled per update (2x with antithetic noise)
  double actor_lr = 3e-4;
  double critic_lr = 3e-4;
  double alpha_lr = 3e-4;
  double log_alpha_init = 0.0;        // alpha = 1 at the start
  double target_entropy_scale = 1.0;  // target entropy = -scale * d_a
  bool learn_alpha = true;
  bool antithetic = true;              // --symmetric 1
  double mean_log_std_penalty = 1e-3;  // 0.001 (mean(mu^2) + mean(log_std^2))
  /// false (reference): a truncated row gets mask 0 like a terminal one; true: only terminated
  /// rows cut the bootstrap
  bool bootstrap_truncated = false;
  // the loop's business (spec §2.4): uniform random actions while total_step <= random_steps,
  // updates every step once total_step >= update_after
  int64_t random_steps = 10000;
  int64_t update_after = 1000;
  /// threads of one update, the caller's included: the target, the critics' forward passes and
  /// the actor's run as parallel tasks, then the two critics' backward passes, then the actor's
  /// two row halves (the results do not depend on it)
  int update_threads = 1;
  uint64_t seed = 1;
  void validate() const;
};

// ---- pieces (spec §3.4) ----

/// y = r + mask gamma (min(q1_target, q2_target) - alpha next_log_prob), all [R] (detach inputs)
at::Tensor sac_critic_target(const at::Tensor& reward, const at::Tensor& mask,
                             const at::Tensor& q1_target, const at::Tensor& q2_target,
                             const at::Tensor& next_log_prob, double alpha, double gamma);

/// MSE(q1, y) + MSE(q2, y); q [B], y [k B] (k = 2 with antithetic noise: the current Q values
/// are duplicated to the k B rows, as the reference does)
at::Tensor sac_critic_loss(const at::Tensor& q1, const at::Tensor& q2, const at::Tensor& y);

/// -mean(q1_pi - alpha log_prob) + penalty (mean(mean^2) + mean(log_std^2))
at::Tensor sac_actor_loss(const at::Tensor& q1_pi, const at::Tensor& log_prob, double alpha,
                          const at::Tensor& mean, const at::Tensor& log_std, double penalty);

/// -mean(log_alpha (log_prob + target_entropy)) with the bracket detached; its gradient raises
/// alpha when the policy's entropy -log_prob is below the target
at::Tensor sac_alpha_loss(const at::Tensor& log_alpha, const at::Tensor& log_prob,
                          double target_entropy);

class Sac final : public RlTrainer {
 public:
  Sac(int obs_dim, int act_dim, const SacConfig& config = {});
  ~Sac() override;

  std::string name() const override { return "sac"; }
  bool on_policy() const override { return false; }
  int64_t batch_size() const override { return config_.batch_size; }
  /// tanh(mean + sigma eps), or tanh(mean) when deterministic (the reference's greedy action)
  at::Tensor act(const at::Tensor& obs, bool deterministic) override;
  /// samples batch_size() rows from the buffer, relabels them, one critic/actor/alpha step
  Metrics update(ReplayBuffer& buffer, RewardFunction& reward) override;
  /// the same on an explicit batch (rewards [B] already relabelled). The critic and actor
  /// gradients come from hand-written backward passes over cached activations (nets/mlp_pass.h;
  /// the same maths as autograd up to float rounding, several times fewer ops; tests compare
  /// them with an autograd oracle)
  Metrics update_batch(const TransitionBatch& batch, const at::Tensor& rewards) {
    return begin_update(batch, nullptr, rewards, /*defer=*/false).finish();
  }
  Metrics update_on(const TransitionBatch& batch, RewardFunction& reward) override {
    return update_batch(batch, reward.reward(batch));
  }
  /// update_batch in two parts: here phase 1 (waited for), the critic target and the
  /// temperature's step, so entropy_coef() has its new value on return; the critics' and the
  /// actor's steps then run as a task on the update threads until finish(). Meanwhile the caller
  /// may read entropy_coef() but nothing else of the trainer. The same results as update_batch
  /// on any number of threads (with one, the task runs inside finish())
  PendingUpdate start_update_batch(const TransitionBatch& batch, const at::Tensor& rewards) {
    return begin_update(batch, nullptr, rewards, /*defer=*/true);
  }
  /// start_update_batch with the rewards relabelled inside the task, on the update threads
  /// (reward.reward(batch) and the critic target are not needed before the critics' step):
  /// batch and reward must stay alive and unchanged until finish()
  PendingUpdate start_update_on(const TransitionBatch& batch, RewardFunction& reward) override {
    return begin_update(batch, &reward, at::Tensor(), /*defer=*/true);
  }
  /// draws the update's noise and starts phase 1 of update_batch (the target's, the critics'
  /// and the actor's forward passes, none of which needs the rewards) as one task on the update
  /// threads; update_batch(batch, ...) waits for it. With one update thread it runs inside that
  /// wait, so the results never depend on the threads. An update on another batch drops the
  /// prepared pass and draws afresh: still deterministic, but the noise it drew is spent, so the
  /// generator's stream then differs from a run that never prepared (the train loop always
  /// updates on the batch it prepared)
  void prepare_update_on(const TransitionBatch& batch) override;
  TaskPool* update_pool() override { return pool_.get(); }
  double entropy_coef() const override;
  /// log pi of a squashed action (atanh inversion; see TanhGaussianPolicy::log_prob)
  at::Tensor log_prob(const at::Tensor& obs, const at::Tensor& act) override;
  GreedyPolicy greedy_snapshot() override;
  void seed_sampler(uint64_t seed) override { gen_.set_current_seed(seed); }
  void save(torch::serialize::OutputArchive& archive) const override;
  void load(torch::serialize::InputArchive& archive) override;

  nets::TanhGaussianPolicy& policy() { return actor_; }
  nets::TanhGaussianPolicy& target_policy() { return target_actor_; }
  nets::TwinQ& critic() { return critic_; }
  nets::TwinQ& target_critic() { return target_critic_; }
  const at::Tensor& log_alpha() const { return log_alpha_; }
  // the optimisers (the tests' autograd oracle of an update steps them too)
  torch::optim::Adam& actor_optimizer() { return *actor_optim_; }
  torch::optim::Adam& critic_optimizer() { return *critic_optim_; }
  torch::optim::Adam& alpha_optimizer() { return *alpha_optim_; }
  double target_entropy() const { return target_entropy_; }
  const SacConfig& config() const { return config_; }
  int64_t num_updates() const { return updates_; }
  at::Generator& generator() { return gen_; }

 private:
  SacConfig config_;
  nets::TanhGaussianPolicy actor_{nullptr}, target_actor_{nullptr};
  nets::TanhGaussianPolicy snapshot_{nullptr};  // greedy_snapshot()'s copy, built on first use
  nets::TwinQ critic_{nullptr}, target_critic_{nullptr};
  at::Tensor log_alpha_;
  double target_entropy_;
  std::unique_ptr<torch::optim::Adam> actor_optim_, critic_optim_, alpha_optim_;
  std::vector<at::Tensor> actor_params_;
  at::Generator gen_;
  int64_t updates_ = 0;
  std::unique_ptr<TaskPool> pool_;  // config_.update_threads
  struct Phase1;                    // prepare_update_on's pending forward passes
  std::unique_ptr<Phase1> phase1_;
  std::unique_ptr<Phase1> start_phase1(const TransitionBatch& batch);
  void drop_phase1();
  // the update up to phases 2 and 3, which run here (update_batch) or as a task (defer); the
  // rewards given, or (reward set, defer) relabelled by `reward` at the start of the task
  PendingUpdate begin_update(const TransitionBatch& batch, RewardFunction* reward,
                             const at::Tensor& rewards, bool defer);
  // phases 2 and 3 of an update (begin_update)
  Metrics update_phases_2_3(const Phase1& ph, const at::Tensor& y, int64_t b, double phase1_ms,
                            double alpha_loss_value, double log_pi_mean,
                            std::chrono::steady_clock::time_point t_start);
};

/// registers the --sac.* options bound to `config` (help texts and defaults beside the fields)
void add_options(CLI::App& app, SacConfig& config);

}  // namespace vild::algo
