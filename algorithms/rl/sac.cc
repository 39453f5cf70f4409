#include "algorithms/rl/sac.h"

#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Functions.h>
#include <ATen/TensorOperators.h>
#include <c10/core/GradMode.h>
#include <torch/csrc/autograd/autograd.h>
#include <torch/optim/adam.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>

#include <cmath>

#include "algorithms/rl/rl_util.h"
#include "nets/module_utils.h"
#include "vild/error.h"

namespace vild::algo {

void SacConfig::validate() const {
  VILD_CHECK(gamma > 0 && gamma <= 1, "sac.gamma must be in (0, 1], got ", gamma);
  VILD_CHECK(tau > 0 && tau <= 1, "sac.tau must be in (0, 1], got ", tau);
  VILD_CHECK(batch_size >= 1, "sac.batch_size must be >= 1, got ", batch_size);
  VILD_CHECK(actor_lr > 0 && critic_lr > 0 && alpha_lr > 0,
             "sac learning rates must be > 0, got actor ", actor_lr, ", critic ", critic_lr,
             ", alpha ", alpha_lr);
  VILD_CHECK(random_steps >= 0 && update_after >= 0,
             "sac.random_steps and sac.update_after must be >= 0, got ", random_steps, " and ",
             update_after);
  VILD_CHECK(!hidden.empty(), "sac.hidden must list at least one width (e.g. 100,100)");
}

// ---- pieces ----

at::Tensor sac_critic_target(const at::Tensor& reward, const at::Tensor& mask,
                             const at::Tensor& q1_target, const at::Tensor& q2_target,
                             const at::Tensor& next_log_prob, double alpha, double gamma) {
  return reward + gamma * mask * (at::min(q1_target, q2_target) - alpha * next_log_prob);
}

at::Tensor sac_critic_loss(const at::Tensor& q1, const at::Tensor& q2, const at::Tensor& y) {
  const int64_t b = q1.size(0);
  VILD_CHECK(y.numel() % b == 0, "sac_critic_loss: target has ", y.numel(),
             " rows, not a multiple of the ", b, " Q rows");
  // duplicating q to k B rows and averaging equals broadcasting over a [k, B] view
  at::Tensor yk = y.view({-1, b});
  return (q1 - yk).square().mean() + (q2 - yk).square().mean();
}

at::Tensor sac_actor_loss(const at::Tensor& q1_pi, const at::Tensor& log_prob, double alpha,
                          const at::Tensor& mean, const at::Tensor& log_std, double penalty) {
  at::Tensor loss = -(q1_pi - alpha * log_prob).mean();
  if (penalty != 0.0) loss = loss + penalty * (mean.square().mean() + log_std.square().mean());
  return loss;
}

at::Tensor sac_alpha_loss(const at::Tensor& log_alpha, const at::Tensor& log_prob,
                          double target_entropy) {
  return -(log_alpha * (log_prob + target_entropy).detach()).mean();
}

// ---- the trainer ----

Sac::Sac(int obs_dim, int act_dim, const SacConfig& config)
    : config_(config), gen_(at::make_generator<at::CPUGeneratorImpl>(config.seed)) {
  config_.validate();
  auto opts = nets::tanh_gaussian_options(obs_dim, act_dim)
                  .hidden(config_.hidden)
                  .activation(config_.activation);
  actor_ = nets::TanhGaussianPolicy(opts);
  target_actor_ = nets::TanhGaussianPolicy(opts);
  critic_ = nets::TwinQ(obs_dim, act_dim, config_.hidden, config_.activation);
  target_critic_ = nets::TwinQ(obs_dim, act_dim, config_.hidden, config_.activation);
  // targets start as hard copies and are never trained directly
  nets::hard_update(*target_actor_, *actor_);
  nets::hard_update(*target_critic_, *critic_);
  for (auto& p : target_actor_->parameters()) p.requires_grad_(false);
  for (auto& p : target_critic_->parameters()) p.requires_grad_(false);
  log_alpha_ = at::full({1}, config_.log_alpha_init, at::kFloat).requires_grad_(true);
  target_entropy_ = -config_.target_entropy_scale * static_cast<double>(act_dim);
  actor_params_ = actor_->parameters();
  actor_optim_ = std::make_unique<torch::optim::Adam>(actor_params_,
                                                      torch::optim::AdamOptions(config_.actor_lr));
  critic_optim_ = std::make_unique<torch::optim::Adam>(
      critic_->parameters(), torch::optim::AdamOptions(config_.critic_lr));
  alpha_optim_ = std::make_unique<torch::optim::Adam>(std::vector<at::Tensor>{log_alpha_},
                                                      torch::optim::AdamOptions(config_.alpha_lr));
}

Sac::~Sac() = default;

double Sac::entropy_coef() const { return std::exp(log_alpha_.item<double>()); }

at::Tensor Sac::act(const at::Tensor& obs, bool deterministic) {
  c10::NoGradGuard no_grad;
  if (deterministic) return actor_->greedy_action(obs);
  return actor_->sample_action(obs, gen_);
}

RlTrainer::GreedyPolicy Sac::greedy_snapshot() {
  return frozen_greedy_copy(snapshot_, actor_);
}

at::Tensor Sac::log_prob(const at::Tensor& obs, const at::Tensor& act) {
  c10::NoGradGuard no_grad;
  return actor_->log_prob(obs, act);
}

Metrics Sac::update(ReplayBuffer& buffer, RewardFunction& reward) {
  VILD_CHECK(buffer.size() > 0, "Sac::update: the replay buffer is empty (add transitions first)");
  TransitionBatch batch = buffer.sample(config_.batch_size);
  at::Tensor r;
  {
    c10::NoGradGuard no_grad;
    r = reward.reward(batch);
  }
  return update_batch(batch, r);
}

Metrics Sac::update_batch(const TransitionBatch& batch, const at::Tensor& rewards) {
  const int64_t b = batch.size();
  const int64_t k = config_.antithetic ? 2 : 1;
  const at::Tensor& obs = batch.obs;
  const at::Tensor r = check_rewards(rewards, b, "Sac::update");
  // mask = 1 - done; the reference's done includes the time limit (spec §10.8)
  at::Tensor done =
      config_.bootstrap_truncated ? batch.terminated : at::max(batch.terminated, batch.truncated);
  const at::Tensor mask = 1.0 - done;
  const double alpha = std::exp(log_alpha_.item<double>());
  auto rep = [k](const at::Tensor& t) { return k == 1 ? t : at::cat({t, t}, 0); };

  // 1. critic: next actions from the target actor (2B rows with antithetic noise), spec §3.4
  at::Tensor y;
  {
    c10::NoGradGuard no_grad;
    nets::PolicySample next = target_actor_->sample_full(batch.next_obs, config_.antithetic, gen_);
    nets::QValues qt = target_critic_->forward_shared_obs(batch.next_obs, next.action);
    y = sac_critic_target(rep(r), rep(mask), qt.q1, qt.q2, next.log_prob, alpha, config_.gamma);
  }
  nets::QValues q = critic_->forward(obs, batch.act);
  at::Tensor critic_loss = sac_critic_loss(q.q1, q.q2, y);
  optimizer_step(*critic_optim_, critic_loss);
  nets::soft_update(*target_critic_, *critic_, config_.tau);

  // 2. actor: Q1 only, gradient w.r.t. the actor's parameters only
  nets::PolicySample pi = actor_->sample_full(obs, config_.antithetic, gen_);
  at::Tensor q1_pi = critic_->q1_shared_obs(obs, pi.action);
  at::Tensor actor_loss =
      sac_actor_loss(q1_pi, pi.log_prob, alpha, pi.mean, pi.log_std, config_.mean_log_std_penalty);
  auto grads = torch::autograd::grad({actor_loss}, actor_params_);
  for (size_t i = 0; i < grads.size(); ++i) actor_params_[i].mutable_grad() = grads[i];
  step_optimizer(*actor_optim_);
  nets::soft_update(*target_actor_, *actor_, config_.tau);

  // 3. temperature, with the step-2 log-probs
  const at::Tensor log_pi = pi.log_prob.detach();
  double alpha_loss_value = 0.0;
  if (config_.learn_alpha) {
    at::Tensor alpha_loss = sac_alpha_loss(log_alpha_, log_pi, target_entropy_);
    optimizer_step(*alpha_optim_, alpha_loss);
    alpha_loss_value = alpha_loss.item<double>();
  }
  ++updates_;
  return {{"loss/critic", critic_loss.item<double>()},
          {"loss/actor", actor_loss.item<double>()},
          {"loss/alpha", alpha_loss_value},
          {"sac/alpha", std::exp(log_alpha_.item<double>())},
          {"sac/q1_mean", q.q1.mean().item<double>()},
          {"sac/entropy", -log_pi.mean().item<double>()}};
}

void Sac::save(torch::serialize::OutputArchive& archive) const {
  auto sub = [&](const char* key, const auto& saveable) {
    torch::serialize::OutputArchive a;
    saveable.save(a);
    archive.write(key, a);
  };
  sub("actor", *actor_);
  sub("target_actor", *target_actor_);
  sub("critic", *critic_);
  sub("target_critic", *target_critic_);
  sub("actor_optim", *actor_optim_);
  sub("critic_optim", *critic_optim_);
  sub("alpha_optim", *alpha_optim_);
  archive.write("log_alpha", log_alpha_.detach());
  archive.write("rng", gen_.get_state());
  write_scalar(archive, "updates", static_cast<double>(updates_));
}

void Sac::load(torch::serialize::InputArchive& archive) {
  auto sub = [&](const char* key, auto& loadable) {
    torch::serialize::InputArchive a;
    archive.read(key, a);
    loadable.load(a);
  };
  sub("actor", *actor_);
  sub("target_actor", *target_actor_);
  sub("critic", *critic_);
  sub("target_critic", *target_critic_);
  sub("actor_optim", *actor_optim_);
  sub("critic_optim", *critic_optim_);
  sub("alpha_optim", *alpha_optim_);
  at::Tensor la, rng;
  archive.read("log_alpha", la);
  {
    c10::NoGradGuard no_grad;
    log_alpha_.copy_(la);
  }
  archive.read("rng", rng);
  gen_.set_state(rng);
  updates_ = static_cast<int64_t>(read_scalar(archive, "updates"));
}

}  // namespace vild::algo
