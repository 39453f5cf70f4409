#include "tests/algorithms/rl_oracles.h"

#include <ATen/Functions.h>
#include <ATen/TensorOperators.h>
#include <c10/core/GradMode.h>
#include <torch/csrc/autograd/autograd.h>
#include <torch/optim/adam.h>
#include <torch/optim/optimizer.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "algorithms/rl/rl_util.h"
#include "nets/gaussian.h"
#include "nets/module_utils.h"
#include "vild/error.h"

namespace vild::algo::oracle {

// ---- TRPO's pieces ----

AutogradFisher::AutogradFisher(nets::GaussianPolicyImpl& policy, const at::Tensor& obs,
                               double damping, bool damping_bug, int64_t bug_rows)
    : n_(obs.size(0)),
      act_dim_(policy.act_dim()),
      num_params_(nets::num_parameters(policy)),
      bug_rows_(bug_rows >= 0 ? bug_rows : obs.size(0)),
      damping_(damping),
      bug_(damping_bug) {
  auto all = policy.parameters();
  // parameter 0 is the log-std (spec §1.1); the mean does not depend on it
  params_.assign(all.begin() + 1, all.end());
  c10::AutoGradMode grad_mode(true);
  nets::GaussianParams gp = policy.forward(obs);
  mu_ = gp.mean.reshape({-1});
  // M = 1/sigma^2 for every (row, dim), detached
  m_ = at::exp(-2.0 * gp.log_std.detach()).reshape({-1});
  // J^T t as a function of the dummy t (double-backward trick), built once
  ones_ = at::ones_like(mu_).requires_grad_(true);
  auto jt = torch::autograd::grad({(mu_ * ones_).sum()}, params_, {}, /*retain_graph=*/true,
                                  /*create_graph=*/true);
  std::vector<at::Tensor> flat;
  for (auto& g : jt) flat.push_back(g.reshape({-1}));
  jt_ = at::cat(flat);
}

at::Tensor AutogradFisher::operator()(const at::Tensor& v) const {
  VILD_CHECK(v.dim() == 1 && v.numel() == num_params_, "AutogradFisher: v has shape ", v.sizes(),
             " but the policy has ", num_params_, " parameters");
  at::Tensor out;
  {
    c10::AutoGradMode grad_mode(true);
    const at::Tensor v_rest = v.narrow(0, act_dim_, num_params_ - act_dim_).detach();
    // J v = d/dt (J^T t) . v
    at::Tensor jv =
        torch::autograd::grad({(jt_ * v_rest).sum()}, {ones_}, {}, /*retain_graph=*/true)[0];
    // J^T (M J v) = d/dtheta sum(M J v * mu)
    at::Tensor mjv = (m_ * jv).detach();
    auto g = torch::autograd::grad({(mjv * mu_).sum()}, params_, {}, /*retain_graph=*/true);
    std::vector<at::Tensor> parts;
    parts.reserve(g.size() + 1);
    parts.push_back(at::zeros({act_dim_}, v.options()));  // log-std block of J^T M J v is zero
    for (auto& gi : g) parts.push_back(gi.reshape({-1}));
    out = at::cat(parts).div_(static_cast<double>(n_));
  }
  c10::NoGradGuard no_grad;
  // S(v): the log-std Fisher 2 v. The reference slices by the size of M (N * d_a), spec §10.2.
  const int64_t s_len = bug_ ? std::min(bug_rows_ * act_dim_, num_params_) : act_dim_;
  out.narrow(0, 0, s_len).add_(v.narrow(0, 0, s_len), 2.0);
  return out.add_(v, damping_);
}

double fit_value(nets::ValueNetImpl& value, torch::optim::Optimizer& optim, const at::Tensor& obs,
                 const at::Tensor& returns, int epochs, int64_t minibatch, at::Generator& gen) {
  const int64_t n = obs.size(0);
  const at::Tensor target = returns.detach();
  double last = 0.0;
  for (int e = 0; e < epochs; ++e) {
    at::Tensor perm = at::randperm(n, gen, at::TensorOptions().dtype(at::kLong));
    const at::Tensor obs_p = obs.index_select(0, perm), target_p = target.index_select(0, perm);
    double sum = 0.0;
    int64_t count = 0;
    for (int64_t start = 0; start < n; start += minibatch) {
      const int64_t len = std::min(minibatch, n - start);
      at::Tensor loss =
          (value.forward(obs_p.narrow(0, start, len)) - target_p.narrow(0, start, len))
              .square()
              .mean();
      optimizer_step(optim, loss);
      sum += loss.item<double>();
      ++count;
    }
    last = count > 0 ? sum / static_cast<double>(count) : 0.0;
  }
  return last;
}

Metrics trpo_update(Trpo& trpo, const TransitionBatch& batch, const at::Tensor& rewards) {
  const TrpoConfig& c = trpo.config();
  nets::GaussianPolicyImpl& policy = *trpo.policy();
  const at::Tensor obs = batch.obs.contiguous();
  const at::Tensor act = batch.act.contiguous();
  const int64_t n = obs.size(0);
  // (a) GAE, (b) the value regression (on the runtime path it runs beside (c), which reads
  // neither the value net nor the random stream, so doing it first changes nothing)
  GaeResult gae =
      on_policy_advantages(*trpo.value(), batch, check_rewards(rewards, n, "oracle::trpo_update"),
                           c.gamma, c.lambda, c.bootstrap_truncated);
  const double value_loss =
      oracle::fit_value(*trpo.value(), trpo.value_optimizer(), obs, gae.returns, c.value_epochs,
                        c.value_minibatch, trpo.generator());
  // (c) the surrogate's gradient at theta_old by autograd
  const at::Tensor adv = gae.advantages;
  nets::GaussianParams old;
  at::Tensor old_lp;
  {
    c10::NoGradGuard no_grad;
    old = policy.forward(obs);
    old_lp = nets::gaussian_log_prob(act, old.mean, old.log_std);
  }
  at::Tensor loss =
      trpo_surrogate_loss(policy.log_prob(obs, act), old_lp, adv, policy.entropy(), c.entropy_coef);
  auto grads = torch::autograd::grad({loss}, policy.parameters());
  std::vector<at::Tensor> flat;
  for (auto& g : grads) flat.push_back(g.reshape({-1}));
  const at::Tensor loss_grad = at::cat(flat);
  const double loss0 = loss.item<double>();

  // CG on the autograd Fisher of the whole batch or of every fisher_stride-th row
  const AutogradFisher fvp = c.fisher_stride > 1
                                 ? AutogradFisher(policy, obs.slice(0, 0, n, c.fisher_stride),
                                                  c.damping, c.fisher_damping_bug, n)
                                 : AutogradFisher(policy, obs, c.damping, c.fisher_damping_bug);
  const at::Tensor neg_grad = -loss_grad;
  at::Tensor residual;
  const at::Tensor stepdir = conjugate_gradient([&](const at::Tensor& v) { return fvp(v); },
                                                neg_grad, c.cg_iters, c.cg_residual_tol, &residual);
  c10::NoGradGuard no_grad;
  const double shs =
      0.5 *
      (c.shs_from_cg ? stepdir.dot(neg_grad - residual) : stepdir.dot(fvp(stepdir))).item<double>();
  const bool usable = std::isfinite(shs) && shs > 0;
  const double beta = usable ? std::sqrt(c.max_kl / shs) : 0.0;
  const at::Tensor fullstep = stepdir * beta;
  const double expected = -loss_grad.dot(fullstep).item<double>();

  // the line search, evaluated from scratch at every candidate
  const at::Tensor x0 = nets::flat_parameters(policy);
  auto loss_at = [&](const at::Tensor& x) {
    nets::set_flat_parameters(policy, x);
    nets::GaussianParams p = policy.forward(obs);
    return trpo_surrogate_loss(nets::gaussian_log_prob(act, p.mean, p.log_std), old_lp, adv,
                               policy.entropy(), c.entropy_coef)
        .item<double>();
  };
  LineSearchResult ls;
  if (usable) {
    ls = line_search(loss_at, x0, fullstep, expected, loss0, c.max_backtracks, c.accept_ratio);
  } else {
    ls.params = x0;
    ls.loss = loss0;
  }
  nets::set_flat_parameters(policy, ls.params);
  double kl = 0.0;  // a rejected (or skipped) step restores theta_old
  if (ls.accepted) {
    const nets::GaussianParams now = policy.forward(obs);
    kl = gaussian_kl(old.mean, old.log_std, now.mean, now.log_std).item<double>();
  }
  return {{"loss/value", value_loss},
          {"loss/policy", loss0},
          {"loss/policy_after", ls.loss},
          {"trpo/kl", kl},
          {"trpo/step_fraction", ls.step_fraction},
          {"trpo/accepted", ls.accepted ? 1.0 : 0.0},
          {"trpo/expected_improve", expected},
          {"policy/entropy", policy.entropy().item<double>()},
          {"policy/batch_rows", static_cast<double>(n)}};
}

// ---- SAC ----

Metrics sac_update(Sac& sac, const TransitionBatch& batch, const at::Tensor& rewards) {
  const SacConfig& c = sac.config();
  const at::Tensor r = check_rewards(rewards, batch.size(), "oracle::sac_update");
  const at::Tensor done =
      c.bootstrap_truncated ? batch.terminated : at::max(batch.terminated, batch.truncated);
  const at::Tensor mask = 1.0 - done;
  const int64_t k = c.antithetic ? 2 : 1;
  const at::Tensor& obs = batch.obs;
  at::Tensor log_alpha = sac.log_alpha();  // the trainer's tensor (a handle, not a copy)
  const double alpha = std::exp(log_alpha.item<double>());
  auto rep = [k](const at::Tensor& t) { return k == 1 ? t : at::cat({t, t}, 0); };

  // 1. critic: next actions from the target actor (2B rows with antithetic noise), spec §3.4
  at::Tensor y;
  {
    c10::NoGradGuard no_grad;
    nets::PolicySample next =
        sac.target_policy()->sample_full(batch.next_obs, c.antithetic, sac.generator());
    nets::QValues qt = sac.target_critic()->forward_shared_obs(batch.next_obs, next.action);
    y = sac_critic_target(rep(r), rep(mask), qt.q1, qt.q2, next.log_prob, alpha, c.gamma);
  }
  nets::QValues q = sac.critic()->forward(obs, batch.act);
  at::Tensor critic_loss = sac_critic_loss(q.q1, q.q2, y);
  optimizer_step(sac.critic_optimizer(), critic_loss);
  nets::soft_update(*sac.target_critic(), *sac.critic(), c.tau);

  // 2. actor: Q1 only, gradient w.r.t. the actor's parameters only
  std::vector<at::Tensor> actor_params = sac.policy()->parameters();
  nets::PolicySample pi = sac.policy()->sample_full(obs, c.antithetic, sac.generator());
  at::Tensor q1_pi = sac.critic()->q1_shared_obs(obs, pi.action);
  at::Tensor actor_loss =
      sac_actor_loss(q1_pi, pi.log_prob, alpha, pi.mean, pi.log_std, c.mean_log_std_penalty);
  auto grads = torch::autograd::grad({actor_loss}, actor_params);
  for (size_t i = 0; i < grads.size(); ++i) actor_params[i].mutable_grad() = grads[i];
  step_optimizer(sac.actor_optimizer());
  nets::soft_update(*sac.target_policy(), *sac.policy(), c.tau);

  // 3. temperature, with the step-2 log-probs
  const at::Tensor log_pi = pi.log_prob.detach();
  double alpha_loss_value = 0.0;
  if (c.learn_alpha) {
    at::Tensor alpha_loss = sac_alpha_loss(log_alpha, log_pi, sac.target_entropy());
    optimizer_step(sac.alpha_optimizer(), alpha_loss);
    alpha_loss_value = alpha_loss.item<double>();
  }
  return {{"loss/critic", critic_loss.item<double>()},
          {"loss/actor", actor_loss.item<double>()},
          {"loss/alpha", alpha_loss_value},
          {"sac/alpha", std::exp(log_alpha.item<double>())},
          {"sac/q1_mean", q.q1.mean().item<double>()},
          {"sac/entropy", -log_pi.mean().item<double>()}};
}

}  // namespace vild::algo::oracle
