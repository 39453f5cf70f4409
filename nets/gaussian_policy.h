// nets/gaussian_policy.h: the reference's Policy_Gaussian (spec §1.1) without squashing.
//
// mean = tanh(Linear(trunk(obs))) (tanh_mean = 1 everywhere in the reference), log-std either a
// free vector (TRPO/PPO/BC: param_std 0) or a state-dependent head (SAC: param_std 1), clamped to
// [-20, 2]. Actions are raw Gaussian samples mean + sigma * eps (TRPO/PPO send them unclipped).
// The squashed variant used by SAC is TanhGaussianPolicy (nets/tanh_gaussian_policy.h).
//
// Log-probabilities and entropies are per row: [B] (the reference keeps a trailing dim of 1).
#pragma once

#include <ATen/core/Generator.h>
#include <ATen/core/Tensor.h>
#include <c10/util/Optional.h>
#include <torch/arg.h>
#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include <cstdint>
#include <vector>

#include "nets/mlp.h"

namespace vild::nets {

/// how the standard deviation is parametrised (spec §1.1 param_std)
enum class StdMode {
  kFree,            // param_std 0: log-std vector [1, d_a], state independent
  kStateDependent,  // param_std 1: log-std = Linear(h) (0.1-scaled head init => log sigma ~ 0)
};

struct GaussianPolicyOptions {
  GaussianPolicyOptions(int64_t obs_dim, int64_t act_dim) : obs_dim_(obs_dim), act_dim_(act_dim) {}
  TORCH_ARG(int64_t, obs_dim);
  TORCH_ARG(int64_t, act_dim);
  TORCH_ARG(std::vector<int64_t>, hidden) = {100, 100};
  TORCH_ARG(Activation, activation) = Activation::kTanh;
  TORCH_ARG(StdMode, std_mode) = StdMode::kFree;
  /// initial value of every entry of the free log-std vector (--log_std, default 0 => sigma 1)
  TORCH_ARG(double, log_std_init) = 0.0;
};

/// the distribution's parameters for B observations
struct GaussianParams {
  at::Tensor mean;     // [B, d_a], tanh-bounded
  at::Tensor log_std;  // [B, d_a], clamped to [-20, 2] (broadcast from [1, d_a] in kFree mode)
};

/// what a reparameterised draw returns. R = B rows, or 2B with antithetic noise: rows [0, B) use
/// +eps and rows [B, 2B) use -eps (spec §1.1 sample_full(symmetric)).
struct PolicySample {
  at::Tensor action;    // [R, d_a] the action sent to the env (raw, or tanh(raw) when squashed)
  at::Tensor log_prob;  // [R] log pi(action | obs), with the tanh correction when squashed
  at::Tensor raw;       // [R, d_a] the pre-squash Gaussian sample mean +- sigma * eps
  at::Tensor mean;      // [B, d_a] of the B input rows (tanh-bounded pre-squash mean)
  at::Tensor log_std;   // [B, d_a] of the B input rows (clamped)
};

/// Policy_Gaussian with squash_action = 0. Parameter order (TRPO's flat vector, spec §1.1):
/// log_std (kFree only), trunk.l0.weight, trunk.l0.bias, trunk.l1..., mean_head.weight,
/// mean_head.bias, then log_std_head.weight, log_std_head.bias (kStateDependent only).
struct GaussianPolicyImpl : torch::nn::Module {
  explicit GaussianPolicyImpl(const GaussianPolicyOptions& options);

  /// mean and clamped log-std for obs [B, obs_dim]
  GaussianParams forward(const at::Tensor& obs);

  /// one reparameterised draw per row: raw = mean + sigma * eps, action = raw
  PolicySample sample(const at::Tensor& obs, c10::optional<at::Generator> gen = c10::nullopt);
  /// the reference's sample_full(s, symmetric): B or 2B rows (see PolicySample)
  PolicySample sample_full(const at::Tensor& obs, bool antithetic,
                           c10::optional<at::Generator> gen = c10::nullopt);
  /// the same with the standard-normal noise eps [B, d_a] given (sample_full draws it with
  /// at::randn({B, d_a}, gen))
  PolicySample sample_full_from_noise(const at::Tensor& obs, bool antithetic,
                                      const at::Tensor& eps);
  /// only the action of sample(obs, gen) (the same draw from the same generator state, without
  /// the log-prob and bookkeeping): what an env step needs
  at::Tensor sample_action(const at::Tensor& obs, c10::optional<at::Generator> gen = c10::nullopt);
  /// log pi(act | obs) [B], act treated as the raw Gaussian sample
  at::Tensor log_prob(const at::Tensor& obs, const at::Tensor& act);
  /// the evaluation action: the mean [B, d_a]
  at::Tensor greedy_action(const at::Tensor& obs);
  /// entropy per row [B] (state dependent in kStateDependent mode)
  at::Tensor entropy(const at::Tensor& obs);
  /// the state-independent entropy (kFree only, spec §1.1 compute_entropy): a 0-dim tensor
  /// d_a (1/2 + 1/2 log 2 pi) + sum_d log sigma_d; throws in kStateDependent mode
  at::Tensor entropy();

  // ---- structure, for TorchScript export and the analytic Fisher product ----
  const GaussianPolicyOptions& options() const { return options_; }
  StdMode std_mode() const { return options_.std_mode(); }
  Activation activation() const { return options_.activation(); }
  int64_t obs_dim() const { return options_.obs_dim(); }
  int64_t act_dim() const { return options_.act_dim(); }
  /// the hidden layers (each followed by activation()); the trunk has no head
  const Mlp& trunk() const { return trunk_; }
  const std::vector<torch::nn::Linear>& hidden_layers() const { return trunk_->hidden_layers(); }
  /// mean = tanh(mean_head(h))
  const torch::nn::Linear& mean_head() const { return mean_head_; }
  /// kStateDependent: log-std = clamp(log_std_head(h), -20, 2); empty holder in kFree mode
  const torch::nn::Linear& log_std_head() const { return log_std_head_; }
  /// kFree: the unclamped free parameter [1, d_a]; undefined in kStateDependent mode
  const at::Tensor& log_std_parameter() const { return log_std_; }

 private:
  GaussianPolicyOptions options_;
  at::Tensor log_std_;
  Mlp trunk_{nullptr};
  torch::nn::Linear mean_head_{nullptr};
  torch::nn::Linear log_std_head_{nullptr};
};
TORCH_MODULE(GaussianPolicy);

/// log pi_k(act | obs) of every member of an ensemble of equally shaped policies, [K, B], in one
/// batched pass: each layer's K weights are stacked (differentiably, so a loss on the result
/// sends each member's gradient to its own parameters) and multiplied with baddbmm. Equals
/// stacking members[k]->log_prob(obs, act) up to rounding. The members must have the same
/// dims, hidden widths and activation and a free log-std (BC's policies; BCND's ensemble).
at::Tensor ensemble_log_prob(std::vector<GaussianPolicy>& members, const at::Tensor& obs,
                             const at::Tensor& act);

}  // namespace vild::nets
