#include "nets/gaussian_policy.h"

#include <ATen/Functions.h>

#include <cmath>
#include <utility>

#include "nets/gaussian.h"
#include "nets/linear.h"
#include "vild/error.h"

namespace vild::nets {

GaussianPolicyImpl::GaussianPolicyImpl(const GaussianPolicyOptions& options) : options_(options) {
  VILD_CHECK(options.obs_dim() >= 1 && options.act_dim() >= 1,
             "GaussianPolicy: obs_dim and act_dim must be >= 1, got ", options.obs_dim(), " and ",
             options.act_dim(), " (pass the env spec's dimensions)");
  VILD_CHECK(std::isfinite(options.log_std_init()), "GaussianPolicy: log_std_init must be finite");
  // spec §1.1: the free log-std is registered first, so it leads the flat parameter vector
  if (options.std_mode() == StdMode::kFree) {
    log_std_ = register_parameter(
        "log_std", at::full({1, options.act_dim()}, options.log_std_init(), at::kFloat));
  }
  trunk_ = register_module("trunk", Mlp(options.obs_dim(), options.hidden(), options.activation()));
  const int64_t h = trunk_->out_features();
  mean_head_ = register_module("mean_head", torch::nn::Linear(h, options.act_dim()));
  init_output_head(mean_head_);
  if (options.std_mode() == StdMode::kStateDependent) {
    log_std_head_ = register_module("log_std_head", torch::nn::Linear(h, options.act_dim()));
    init_output_head(log_std_head_);
  }
}

GaussianParams GaussianPolicyImpl::forward(const at::Tensor& obs) {
  at::Tensor h = trunk_->forward(obs);
  GaussianParams p;
  p.mean = fast_tanh(linear(h, mean_head_));
  if (log_std_head_) {
    p.log_std = at::clamp(linear(h, log_std_head_), kLogStdMin, kLogStdMax);
  } else {
    p.log_std = at::clamp(log_std_, kLogStdMin, kLogStdMax).expand_as(p.mean);
  }
  return p;
}

PolicySample GaussianPolicyImpl::sample(const at::Tensor& obs, c10::optional<at::Generator> gen) {
  return sample_full(obs, false, std::move(gen));
}

PolicySample GaussianPolicyImpl::sample_full(const at::Tensor& obs, bool antithetic,
                                             c10::optional<at::Generator> gen) {
  at::Tensor eps =
      at::randn({obs.size(0), act_dim()}, std::move(gen), at::TensorOptions(at::kFloat));
  return sample_full_from_noise(obs, antithetic, eps);
}

PolicySample GaussianPolicyImpl::sample_full_from_noise(const at::Tensor& obs, bool antithetic,
                                                        const at::Tensor& eps) {
  GaussianParams p = forward(obs);
  VILD_CHECK(eps.sizes() == p.mean.sizes(),
             "GaussianPolicy::sample_full_from_noise: eps has shape ", eps.sizes(),
             ", expected the mean's ", p.mean.sizes());
  at::Tensor noise = at::exp(p.log_std) * eps;
  PolicySample s;
  // log N(mu +- sigma eps; mu, sigma) depends on eps only through eps^2 (same value and gradient
  // as evaluating the density at raw)
  at::Tensor lp = gaussian_log_prob_from_noise(eps, p.log_std);
  if (antithetic) {
    s.raw = at::cat({p.mean + noise, p.mean - noise}, 0);
    s.log_prob = at::cat({lp, lp}, 0);
  } else {
    s.raw = p.mean + noise;
    s.log_prob = lp;
  }
  s.action = s.raw;
  s.mean = p.mean;
  s.log_std = p.log_std;
  return s;
}

at::Tensor GaussianPolicyImpl::sample_action(const at::Tensor& obs,
                                             c10::optional<at::Generator> gen) {
  at::Tensor h = trunk_->forward(obs);
  at::Tensor mean = fast_tanh(linear(h, mean_head_));
  at::Tensor eps = at::randn(mean.sizes(), std::move(gen), mean.options());
  // sigma * eps as in sample_full (kFree: sigma of the [1, d_a] vector, broadcast)
  at::Tensor log_std = log_std_head_ ? linear(h, log_std_head_) : log_std_;
  return mean + at::exp(at::clamp(log_std, kLogStdMin, kLogStdMax)) * eps;
}

at::Tensor GaussianPolicyImpl::log_prob(const at::Tensor& obs, const at::Tensor& act) {
  GaussianParams p = forward(obs);
  return gaussian_log_prob(act, p.mean, p.log_std);
}

at::Tensor GaussianPolicyImpl::greedy_action(const at::Tensor& obs) {
  ExactTorchOpsGuard exact;  // the exported policy's arithmetic (nets/torchscript_export.cc)
  return forward(obs).mean;
}

at::Tensor GaussianPolicyImpl::entropy(const at::Tensor& obs) {
  if (std_mode() == StdMode::kFree) return entropy().expand({obs.size(0)});
  return gaussian_entropy(forward(obs).log_std);
}

at::Tensor GaussianPolicyImpl::entropy() {
  VILD_CHECK(std_mode() == StdMode::kFree,
             "GaussianPolicy::entropy(): the state-dependent policy has no state-independent "
             "entropy (call entropy(obs))");
  return gaussian_entropy(at::clamp(log_std_, kLogStdMin, kLogStdMax)).squeeze(0);
}

at::Tensor ensemble_log_prob(std::vector<GaussianPolicy>& members, const at::Tensor& obs,
                             const at::Tensor& act) {
  VILD_CHECK(!members.empty(), "ensemble_log_prob: no members");
  const GaussianPolicyImpl& first = *members.front();
  const auto k = static_cast<int64_t>(members.size());
  for (const auto& m : members) {
    VILD_CHECK(m->std_mode() == StdMode::kFree && m->obs_dim() == first.obs_dim() &&
                   m->act_dim() == first.act_dim() && m->activation() == first.activation() &&
                   m->options().hidden() == first.options().hidden(),
               "ensemble_log_prob: every member needs the first's dims, hidden widths, "
               "activation and a free log-std");
  }
  VILD_CHECK(obs.dim() == 2 && obs.size(1) == first.obs_dim() && act.dim() == 2 &&
                 act.size(1) == first.act_dim() && act.size(0) == obs.size(0),
             "ensemble_log_prob: expected obs [B, ", first.obs_dim(), "] and act [B, ",
             first.act_dim(), "], got ", obs.sizes(), " and ", act.sizes());
  // W^T [K, in, out] and b [K, 1, out] of one layer across the members
  auto stacked = [&](auto layer_of) {
    std::vector<at::Tensor> w, b;
    for (auto& m : members) {
      const torch::nn::Linear& l = layer_of(*m);
      w.push_back(l->weight.t());
      b.push_back(l->bias.unsqueeze(0));
    }
    return std::make_pair(at::stack(w), at::stack(b));
  };
  at::Tensor h = obs.unsqueeze(0).expand({k, obs.size(0), obs.size(1)});
  for (size_t i = 0; i < first.hidden_layers().size(); ++i) {
    const auto [w, b] = stacked([i](GaussianPolicyImpl& m) -> const torch::nn::Linear& {
      return m.hidden_layers()[i];
    });
    h = apply_activation(at::baddbmm(b, h, w), first.activation());
  }
  const auto [w, b] = stacked([](GaussianPolicyImpl& m) -> const torch::nn::Linear& {
    return m.mean_head();
  });
  const at::Tensor mean = fast_tanh(at::baddbmm(b, h, w));
  std::vector<at::Tensor> ls;
  for (auto& m : members) ls.push_back(m->log_std_parameter());
  const at::Tensor log_std = at::clamp(at::stack(ls), kLogStdMin, kLogStdMax).expand_as(mean);
  return gaussian_log_prob(act.unsqueeze(0).expand_as(mean), mean, log_std);
}

}  // namespace vild::nets
