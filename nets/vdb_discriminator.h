// nets/vdb_discriminator.h: VAIL's variational discriminator bottleneck (reference_spec §4.6).
//
// A trunk MLP on [s, a] gives h; two heads (0.1 init) give z_mean and z_logstd [B, z_dim]; the
// score (logit) is a Linear(z_dim -> 1) head (0.1 init) applied to z. Training uses the
// stochastic z = z_mean + exp(z_logstd) eps; the reward uses the deterministic score(z_mean).
#pragma once

#include <ATen/core/Generator.h>
#include <ATen/core/Tensor.h>
#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include <cstdint>
#include <vector>

#include "nets/mlp.h"

namespace vild::nets {

struct VdbOutput {
  at::Tensor score;     // [B] logit of the (stochastic or deterministic) z
  at::Tensor z_mean;    // [B, z_dim]
  at::Tensor z_logstd;  // [B, z_dim]
};

struct VdbDiscriminatorImpl : torch::nn::Module {
  VdbDiscriminatorImpl(int64_t obs_dim, int64_t act_dim, std::vector<int64_t> hidden = {100, 100},
                       Activation act = Activation::kTanh, int64_t z_dim = 128);

  /// the encoder's heads on [s, a] rows [B, obs_dim + act_dim]
  std::pair<at::Tensor, at::Tensor> encode(const at::Tensor& x);
  /// stochastic forward: z = z_mean + exp(z_logstd) eps, eps ~ N(0, I) from gen
  VdbOutput forward(const at::Tensor& x, at::Generator& gen);
  /// deterministic score(z_mean) [B] (the reward's logit)
  at::Tensor score_mean(const at::Tensor& x);
  /// score of given z rows [B, z_dim]
  at::Tensor score(const at::Tensor& z);

  int64_t obs_dim() const { return obs_dim_; }
  int64_t act_dim() const { return act_dim_; }
  int64_t z_dim() const { return z_dim_; }

 private:
  int64_t obs_dim_, act_dim_, z_dim_;
  Mlp trunk_{nullptr};
  torch::nn::Linear mean_head_{nullptr}, logstd_head_{nullptr}, score_head_{nullptr};
};
TORCH_MODULE(VdbDiscriminator);

}  // namespace vild::nets
