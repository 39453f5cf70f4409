// nets/tanh_gaussian_policy.h: the reference's squashed Policy_Gaussian (squash_action = 1, SAC).
//
// raw ~ N(mean, sigma) with the tanh-bounded mean of GaussianPolicy, action = tanh(raw) (a_bound
// is always 1), log p(a) = log N(raw) - sum_d log(1 - tanh(raw)^2 + 1e-8) (spec §0.2). The
// default std parametrisation is the state-dependent head (param_std 1).
#pragma once

#include <ATen/core/Generator.h>
#include <ATen/core/Tensor.h>
#include <c10/util/Optional.h>
#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include <cstdint>

#include "nets/gaussian_policy.h"

namespace vild::nets {

/// GaussianPolicyOptions with std_mode = kStateDependent and relu (the SAC defaults, spec §0.1)
GaussianPolicyOptions tanh_gaussian_options(int64_t obs_dim, int64_t act_dim);

/// the squashed policy; its parameters are those of the inner GaussianPolicy ("gaussian."), in
/// the same order
struct TanhGaussianPolicyImpl : torch::nn::Module {
  explicit TanhGaussianPolicyImpl(const GaussianPolicyOptions& options);

  /// pre-squash mean (tanh-bounded) and clamped log-std
  GaussianParams forward(const at::Tensor& obs) { return gaussian_->forward(obs); }

  /// one reparameterised draw per row: action = tanh(mean + sigma * eps)
  PolicySample sample(const at::Tensor& obs, c10::optional<at::Generator> gen = c10::nullopt);
  /// only the action of sample(obs, gen): tanh(mean + sigma eps), the same draw
  at::Tensor sample_action(const at::Tensor& obs, c10::optional<at::Generator> gen = c10::nullopt);
  /// sample_full(s, symmetric) of spec §1.1/§3.4 (B or 2B rows, see PolicySample)
  PolicySample sample_full(const at::Tensor& obs, bool antithetic,
                           c10::optional<at::Generator> gen = c10::nullopt);
  /// the same with the noise given (see GaussianPolicyImpl::sample_full_from_noise)
  PolicySample sample_full_from_noise(const at::Tensor& obs, bool antithetic,
                                      const at::Tensor& eps);
  /// log pi(act | obs) [B] of a squashed action: raw = atanh(act) (act clamped to |a| <= 1 - 1e-6),
  /// then the corrected density. (The reference's get_log_prob instead treats act as raw, §10.6.)
  at::Tensor log_prob(const at::Tensor& obs, const at::Tensor& act);
  /// log pi of the squashed action tanh(raw) given the raw sample [B]
  at::Tensor log_prob_raw(const at::Tensor& obs, const at::Tensor& raw);
  /// the reference's evaluation action tanh(mean) = tanh(tanh(Linear(h))) (spec §1.1)
  at::Tensor greedy_action(const at::Tensor& obs);

  /// the underlying unsquashed Gaussian (its layers are what TorchScript export rebuilds)
  const GaussianPolicy& gaussian() const { return gaussian_; }
  const GaussianPolicyOptions& options() const { return gaussian_->options(); }

 private:
  GaussianPolicy gaussian_{nullptr};
};
TORCH_MODULE(TanhGaussianPolicy);

}  // namespace vild::nets
