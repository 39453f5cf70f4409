#include "algorithms/rl/sac.h"

#include <CLI/CLI.hpp>
#include "algorithms/options.h"

#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Functions.h>
#include <ATen/TensorOperators.h>
#include <c10/core/GradMode.h>
#include <torch/optim/adam.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>

#include <chrono>
#include <cmath>
#include <exception>
#include <iterator>

#include "algorithms/rl/rl_util.h"
#include "nets/gaussian.h"
#include "nets/gemm.h"
#include "nets/mlp_pass.h"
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
  VILD_CHECK(update_threads >= 1, "sac.update_threads must be >= 1, got ", update_threads);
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
  pool_ = std::make_unique<TaskPool>(config_.update_threads);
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

Sac::~Sac() { drop_phase1(); }

double Sac::entropy_coef() const { return std::exp(log_alpha_.item<double>()); }

at::Tensor Sac::act(const at::Tensor& obs, bool deterministic) {
  c10::NoGradGuard no_grad;
  if (deterministic) return actor_->greedy_action(obs);
  return actor_->sample_action(obs, gen_);
}

RlTrainer::GreedyPolicy Sac::greedy_snapshot() { return frozen_greedy_copy(snapshot_, actor_); }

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

namespace {

// d/d raw of log pi's tanh correction -sum log(1 - a^2 + 1e-8), a = tanh(raw)
at::Tensor tanh_correction_grad(const at::Tensor& a) {
  const at::Tensor one_minus = 1.0 - a.square();
  return 2.0 * a * one_minus / (one_minus + nets::kTanhEps);
}

// GaussianPolicyImpl::sample_full_from_noise and TanhGaussianPolicy's squash (k = 2: antithetic
// rows), keeping what the actor's backward pass needs
struct SquashedSample {
  nets::MlpPass trunk;
  at::Tensor mean, log_std_pre, log_std, noise, action, log_prob;
};

SquashedSample squashed_sample(const nets::GaussianPolicyImpl& policy, const at::Tensor& obs,
                               const at::Tensor& eps, int64_t k) {
  VILD_CHECK(policy.std_mode() == nets::StdMode::kStateDependent,
             "Sac: the update needs the state-dependent log-std head (param_std 1)");
  SquashedSample s;
  s.trunk = nets::mlp_forward_cached(*policy.trunk(), obs);
  const at::Tensor& h = s.trunk.out;
  s.mean =
      nets::fast_tanh(nets::addmm(policy.mean_head()->bias, h, policy.mean_head()->weight.t()));
  s.log_std_pre = nets::addmm(policy.log_std_head()->bias, h, policy.log_std_head()->weight.t());
  s.log_std = at::clamp(s.log_std_pre, nets::kLogStdMin, nets::kLogStdMax);
  s.noise = at::exp(s.log_std) * eps;
  const at::Tensor raw =
      k == 1 ? s.mean + s.noise : at::cat({s.mean + s.noise, s.mean - s.noise}, 0);
  const at::Tensor lp = nets::gaussian_log_prob_from_noise(eps, s.log_std);
  s.action = at::tanh(raw);
  s.log_prob = (k == 1 ? lp : at::cat({lp, lp}, 0)) - nets::tanh_log_det(raw);
  return s;
}

}  // namespace

// phase 1 of update_batch: everything before the rewards enter
struct Sac::Phase1 {
  TransitionBatch batch;  // (shallow copies: the tensors the passes read)
  at::Tensor obs;         // batch.obs, contiguous
  at::Tensor eps_next, eps_pi;
  double alpha = 0;
  int64_t k = 1;
  // the target's next-state values, the critics' and the actor's passes on the batch
  at::Tensor qt1, qt2, next_log_prob;
  nets::MlpPass q1_pass, q2_pass;
  SquashedSample pi;
  TaskPool::Handle tasks[2];
};

std::unique_ptr<Sac::Phase1> Sac::start_phase1(const TransitionBatch& batch) {
  auto ph = std::make_unique<Phase1>();
  Phase1& p = *ph;
  p.batch = batch;
  p.obs = batch.obs.contiguous();
  p.k = config_.antithetic ? 2 : 1;
  p.alpha = std::exp(log_alpha_.item<double>());
  // the noise in the reference's order: the target actor's draw, then the actor's (the tests'
  // autograd oracle draws it with sample_full in that order and must see the same numbers)
  const int64_t b = batch.size(), d_a = actor_->options().act_dim();
  const auto f32 = at::TensorOptions(at::kFloat);
  p.eps_next = at::randn({b, d_a}, gen_, f32);
  p.eps_pi = at::randn({b, d_a}, gen_, f32);
  // two tasks: a worker runs them beside the reward learner's update (prepare_update_on), or
  // the worker and the waiting caller one each
  p.tasks[0] = pool_->submit([this, &p] {
    c10::NoGradGuard ng;
    const SquashedSample next =
        squashed_sample(*target_actor_->gaussian(), p.batch.next_obs, p.eps_next, p.k);
    p.qt1 =
        nets::mlp_forward_shared_cached(*target_critic_->q1_net(), p.batch.next_obs, next.action)
            .out.squeeze(1);
    p.qt2 =
        nets::mlp_forward_shared_cached(*target_critic_->q2_net(), p.batch.next_obs, next.action)
            .out.squeeze(1);
    p.next_log_prob = next.log_prob;
  });
  p.tasks[1] = pool_->submit([this, &p] {
    c10::NoGradGuard ng;
    const at::Tensor x = at::cat({p.obs, p.batch.act}, -1);
    p.q1_pass = nets::mlp_forward_cached(*critic_->q1_net(), x);
    p.q2_pass = nets::mlp_forward_cached(*critic_->q2_net(), x);
    p.pi = squashed_sample(*actor_->gaussian(), p.obs, p.eps_pi, p.k);
  });
  return ph;
}

void Sac::drop_phase1() {
  if (!phase1_) return;
  if (pool_)
    for (const auto& t : phase1_->tasks) pool_->cancel(t);  // waits for a task that has started
  phase1_.reset();
}

void Sac::prepare_update_on(const TransitionBatch& batch) {
  drop_phase1();
  phase1_ = start_phase1(batch);
}

// The update of spec §3.4 with hand-written backward passes (nets/mlp_pass.h). Phases, each a
// set of tasks for the pool: (1) the target's || the critics' and the actor's forward passes
// (started by prepare_update_on or here; they do not need the rewards, and time/forward_ms is
// what is left of them to wait for); then, on the calling thread, the critic target and the
// temperature's step (it needs only phase 1's log-probabilities, and the critic and actor losses
// use the temperature from before it, as the reference's order does); (2) the two critics'
// backward passes and Adam steps; (3) the actor's backward pass in two row halves (always two,
// summed in order) || the target critic's soft update. Deferred (start_update_batch), phases 2
// and 3 are one task on the pool, which the returned PendingUpdate waits for: a reward learner's
// next steps that read only the temperature run beside it (RlTrainer::start_update_on).
PendingUpdate Sac::begin_update(const TransitionBatch& batch, RewardFunction* reward,
                                const at::Tensor& rewards, bool defer) {
  c10::NoGradGuard no_grad;
  using Clock = std::chrono::steady_clock;
  const auto t_start = Clock::now();
  const int64_t b = batch.size();
  VILD_CHECK(reward == nullptr || defer, "Sac::begin_update: a reward function only with defer");
  // rewards given: checked before anything changes
  const at::Tensor r_given =
      reward == nullptr ? check_rewards(rewards, b, "Sac::update") : at::Tensor();
  // phase 1 as prepared for this batch, else now
  if (!phase1_ || !phase1_->batch.obs.is_same(batch.obs) ||
      !phase1_->batch.act.is_same(batch.act) || !phase1_->batch.next_obs.is_same(batch.next_obs)) {
    drop_phase1();
    phase1_ = start_phase1(batch);
  }
  // the task below owns phase 1's passes; both of its tasks end before they can go
  std::shared_ptr<Phase1> ph(std::move(phase1_));
  pool_->wait_all(ph->tasks, std::size(ph->tasks));
  // mask = 1 - done; the reference's done includes the time limit (spec §10.8)
  const at::Tensor done =
      config_.bootstrap_truncated ? batch.terminated : at::max(batch.terminated, batch.truncated);
  const at::Tensor mask = 1.0 - done;
  const int64_t k = ph->k;
  // phase 1's end: the critic target with the rewards (it reads phase 1's alpha, not the
  // temperature step's below)
  const double gamma = config_.gamma;
  auto target = [ph, mask, k, gamma](const at::Tensor& r) {
    auto rep = [k](const at::Tensor& t) { return k == 1 ? t : at::cat({t, t}, 0); };
    return sac_critic_target(rep(r), rep(mask), ph->qt1, ph->qt2, ph->next_log_prob, ph->alpha,
                             gamma);
  };
  // temperature: d/dlog alpha of -mean(log alpha (log pi + target)) = -mean(log pi + target)
  const double log_pi_mean = ph->pi.log_prob.mean().item<double>();
  double alpha_loss_value = 0.0;
  if (config_.learn_alpha) {
    const double bracket = log_pi_mean + target_entropy_;
    alpha_loss_value = -log_alpha_.item<double>() * bracket;
    log_alpha_.mutable_grad() = at::full({1}, -bracket, at::TensorOptions(at::kFloat));
    step_optimizer(*alpha_optim_);
  }
  const double phase1_ms =
      std::chrono::duration<double, std::milli>(Clock::now() - t_start).count();
  if (!defer) {  // no task: the caller waits for the end at once (update_batch)
    const Metrics m = update_phases_2_3(*ph, target(r_given), b, phase1_ms, alpha_loss_value,
                                        log_pi_mean, t_start);
    return PendingUpdate([m] { return m; });
  }
  auto result = std::make_shared<Metrics>();
  // the rewards' relabelling (the reward net's forward pass) and the target in the task too: the
  // caller's thread is free for the reward learner's next steps once the temperature is stepped
  TaskPool::Handle rest = pool_->submit([this, ph, reward, r_given, target, &batch, b, phase1_ms,
                                         alpha_loss_value, log_pi_mean, t_start, result] {
    c10::NoGradGuard no_grad_here;
    const at::Tensor r =
        reward != nullptr ? check_rewards(reward->reward(batch), b, "Sac::update") : r_given;
    *result =
        update_phases_2_3(*ph, target(r), b, phase1_ms, alpha_loss_value, log_pi_mean, t_start);
  });
  return PendingUpdate([this, rest, result] {
    pool_->wait(rest);
    return *result;
  });
}

Metrics Sac::update_phases_2_3(const Phase1& p, const at::Tensor& y, int64_t b, double phase1_ms,
                               double alpha_loss_value, double log_pi_mean,
                               std::chrono::steady_clock::time_point t_start) {
  c10::NoGradGuard no_grad;  // (a pool thread's own mode)
  using Clock = std::chrono::steady_clock;
  auto ms_since = [](Clock::time_point t) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
  };
  const Phase1* ph = &p;
  const int64_t k = ph->k;
  const int64_t rows = k * b;
  const int64_t d_a = actor_->options().act_dim();
  const at::Tensor& obs = ph->obs;
  const double alpha = ph->alpha;
  const auto f32 = at::TensorOptions(at::kFloat);

  const nets::MlpImpl& q1_net = *critic_->q1_net();
  const nets::MlpImpl& q2_net = *critic_->q2_net();
  const nets::GaussianPolicyImpl& actor = *actor_->gaussian();

  const nets::MlpPass& q1_pass = ph->q1_pass;
  const nets::MlpPass& q2_pass = ph->q2_pass;
  const SquashedSample& pi = ph->pi;
  const nets::MlpPass& trunk = pi.trunk;
  const at::Tensor &mean = pi.mean, &log_std_pre = pi.log_std_pre, &log_std = pi.log_std;
  const at::Tensor &noise = pi.noise, &action = pi.action;

  const auto t_phase2 = Clock::now();
  // ---- phase 2: MSE(q_j, y) over k B rows (y viewed [k, B]); d/dq_j = 2 sum_c (q_j - y_c) / kB
  const at::Tensor yk = y.view({k, b});
  double losses[2] = {0.0, 0.0};
  auto critic_backward = [&](int j) {
    return [&, j] {
      c10::NoGradGuard ng;
      const nets::MlpImpl& net = j == 0 ? q1_net : q2_net;
      const nets::MlpPass& pass = j == 0 ? q1_pass : q2_pass;
      const at::Tensor diff = pass.out.view({1, b}) - yk;
      losses[j] = diff.square().mean().item<double>();
      nets::mlp_backward_to_grads(net, pass,
                                  diff.sum(0).mul_(2.0 / static_cast<double>(rows)).unsqueeze(1));
      // this net's share of the critic optimiser's step (the two shares are independent)
      nets::adam_step(*critic_optim_, net.parameters());
    };
  };
  nets::adam_prepare(*critic_optim_);  // the two tasks below only look their states up
  pool_->run({critic_backward(0), critic_backward(1)});
  const double critic_loss = losses[0] + losses[1];
  const double phase2_ms = ms_since(t_phase2);
  const auto t_phase3 = Clock::now();

  // ---- phase 3: the actor loss -mean(q1(s, a) - alpha log pi) + penalty, two halves of the B
  // states (each with its k antithetic rows)
  const double penalty = config_.mean_log_std_penalty;
  const double inv_rows = 1.0 / static_cast<double>(rows);
  const double inv_elems = 1.0 / static_cast<double>(b * d_a);
  std::vector<at::Tensor> half_grads[2];
  double q1_sums[2] = {0.0, 0.0};
  auto actor_half = [&](int half) {
    return [&, half] {
      c10::NoGradGuard ng;
      const int64_t begin = b * half / 2, len = b * (half + 1) / 2 - begin;
      std::vector<at::Tensor> a_parts;
      for (int64_t c = 0; c < k; ++c) a_parts.push_back(action.narrow(0, c * b + begin, len));
      const at::Tensor a_half = k == 1 ? a_parts[0] : at::cat(a_parts, 0);  // [k len, d_a]
      nets::MlpPass qp = nets::mlp_forward_shared_cached(q1_net, obs.narrow(0, begin, len), a_half);
      q1_sums[half] = qp.out.sum().item<double>();
      const at::Tensor g_a =
          nets::mlp_backward(q1_net, qp, at::full({k * len, 1}, -inv_rows, f32), nullptr, true);
      // raw = mean +- sigma eps, a = tanh(raw); log pi = log N(eps; log sigma) - tanh correction
      const at::Tensor sig_eps = noise.narrow(0, begin, len);
      at::Tensor g_mean = at::zeros({len, d_a}, f32), g_ls = at::zeros({len, d_a}, f32);
      for (int64_t c = 0; c < k; ++c) {
        const at::Tensor a_c = a_parts[c];
        const at::Tensor g_raw = g_a.narrow(0, c * len, len) * (1.0 - a_c.square()) +
                                 tanh_correction_grad(a_c) * (alpha * inv_rows);
        g_mean.add_(g_raw);
        g_ls.addcmul_(g_raw, sig_eps, c == 0 ? 1.0 : -1.0);
      }
      const at::Tensor mean_h = mean.narrow(0, begin, len);
      const at::Tensor ls_h = log_std.narrow(0, begin, len);
      // log N(eps; log sigma) has d/dlog sigma = -1 in each of the k copies; the penalty terms
      g_ls.add_(-static_cast<double>(k) * alpha * inv_rows).add_(ls_h, 2.0 * penalty * inv_elems);
      g_mean.add_(mean_h, 2.0 * penalty * inv_elems);
      const at::Tensor ls_pre = log_std_pre.narrow(0, begin, len);
      const at::Tensor g_ls_pre =
          g_ls.mul_(((ls_pre >= nets::kLogStdMin) & (ls_pre <= nets::kLogStdMax)).to(at::kFloat));
      const at::Tensor g_mean_pre = g_mean.mul_(1.0 - mean_h.square());
      // heads, then the trunk; gradients in the actor's parameter order: trunk, mean head,
      // log-std head
      const at::Tensor h = trunk.out.narrow(0, begin, len);
      std::vector<at::Tensor>& grads = half_grads[half];
      const at::Tensor g_h = nets::mm(g_mean_pre, actor.mean_head()->weight);
      nets::gemm_out(g_h, g_ls_pre, actor.log_std_head()->weight, /*accumulate=*/true);
      nets::mlp_backward(*actor.trunk(), trunk, g_h, &grads, false, begin, len);
      grads.push_back(nets::mm(g_mean_pre.t(), h));
      grads.push_back(g_mean_pre.sum(0));
      grads.push_back(nets::mm(g_ls_pre.t(), h));
      grads.push_back(g_ls_pre.sum(0));
    };
  };
  pool_->run({actor_half(0), actor_half(1),
              [&] { nets::soft_update(*target_critic_, *critic_, config_.tau); }});
  VILD_CHECK(half_grads[0].size() == actor_params_.size(), "Sac::update: the actor has ",
             actor_params_.size(), " parameters but its backward pass produced ",
             half_grads[0].size(),
             " gradients (the policy must be a state-dependent-std TanhGaussianPolicy)");
  for (size_t i = 0; i < actor_params_.size(); ++i) {
    actor_params_[i].mutable_grad() = half_grads[0][i].add_(half_grads[1][i]);
  }
  step_optimizer(*actor_optim_);
  nets::soft_update(*target_actor_, *actor_, config_.tau);
  const double phase3_ms = ms_since(t_phase3);
  const double actor_loss =
      -(q1_sums[0] + q1_sums[1]) * inv_rows + alpha * log_pi_mean +
      penalty * (mean.square().mean().item<double>() + log_std.square().mean().item<double>());

  ++updates_;
  return {{"loss/critic", critic_loss},
          {"loss/actor", actor_loss},
          {"loss/alpha", alpha_loss_value},
          {"sac/alpha", std::exp(log_alpha_.item<double>())},
          {"sac/q1_mean", q1_pass.out.mean().item<double>()},
          {"sac/entropy", -log_pi_mean},
          {"time/forward_ms", phase1_ms},
          {"time/critic_ms", phase2_ms},
          {"time/actor_ms", phase3_ms},
          {"time/update_ms", ms_since(t_start)}};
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
  drop_phase1();  // passes prepared with the parameters being replaced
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

void add_options(CLI::App& app, SacConfig& c) {
  app.add_option("--sac.hidden", c.hidden, "Hidden widths")->capture_default_str();
  add_activation_option(app, "--sac.activation", c.activation);
  app.add_option("--sac.gamma", c.gamma, "Discount")->capture_default_str();
  app.add_option("--sac.tau", c.tau, "Target smoothing")->capture_default_str();
  app.add_option("--sac.batch-size", c.batch_size, "Minibatch rows")->capture_default_str();
  app.add_option("--sac.actor-lr", c.actor_lr, "Actor learning rate")->capture_default_str();
  app.add_option("--sac.critic-lr", c.critic_lr, "Critic learning rate")->capture_default_str();
  app.add_option("--sac.alpha-lr", c.alpha_lr, "Temperature learning rate")->capture_default_str();
  app.add_option("--sac.learn-alpha", c.learn_alpha, "Learn the temperature")->capture_default_str();
  app.add_option("--sac.antithetic", c.antithetic, "Antithetic action sampling")->capture_default_str();
  app.add_option("--sac.random-steps", c.random_steps, "Uniform random actions for the first steps")
      ->capture_default_str();
  app.add_option("--sac.update-after", c.update_after, "First update at this step")->capture_default_str();
}

}  // namespace vild::algo
