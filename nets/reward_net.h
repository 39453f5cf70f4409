// nets/reward_net.h: the reward network / discriminator of every IRL method (spec §4.2) and
// VILD's r_phi (spec §5.1).
//
// An MLP on [s, a] gives a scalar logit f. The output transform depends on `clip`:
//   clip > 0: x = clip * sigmoid(f)   (bounded reward in (0, clip); ME-IRL, AIRL, VILD linear: 5)
//   clip < 0: x = -clip * tanh(f)     (present in the reference, unused)
//   clip = 0: x = f                   (raw logits; GAIL, VAIL, VILD with the log-sigmoid reward)
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include <cstdint>
#include <vector>

#include "nets/mlp.h"

namespace vild::nets {

struct RewardNetImpl : torch::nn::Module {
  RewardNetImpl(int64_t obs_dim, int64_t act_dim, std::vector<int64_t> hidden = {100, 100},
                Activation act = Activation::kTanh, double clip = 5.0);

  /// the logit f(s, a) [B] of x = [s, a] rows [B, obs_dim + act_dim]
  at::Tensor logits(const at::Tensor& x);
  /// the transformed output x(f) [B] (see the file comment) of [s, a] rows
  at::Tensor forward(const at::Tensor& x);
  /// the same on separate state and action tensors
  at::Tensor forward(const at::Tensor& obs, const at::Tensor& act);
  at::Tensor logits(const at::Tensor& obs, const at::Tensor& act);
  /// x(f) [k B] of the rows [s_i, a_j] whose states are obs [B, obs_dim] repeated k times (act
  /// [k B, act_dim], k blocks of B rows): the first layer's state part is computed once per state
  /// and the input gradient covers the actions only (Mlp::forward_shared)
  at::Tensor forward_shared_obs(const at::Tensor& obs, const at::Tensor& act);
  /// x(f) for given logits
  at::Tensor transform(const at::Tensor& f) const;

  double clip() const { return clip_; }
  int64_t obs_dim() const { return obs_dim_; }
  int64_t act_dim() const { return act_dim_; }
  const Mlp& mlp() const { return mlp_; }

 private:
  int64_t obs_dim_, act_dim_;
  double clip_;
  Mlp mlp_{nullptr};
};
TORCH_MODULE(RewardNet);

}  // namespace vild::nets
