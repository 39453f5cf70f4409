// nets/twin_q.h: the reference's Value_2 (spec §1.3): two independent MLPs on [s, a].
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include <cstdint>
#include <vector>

#include "nets/mlp.h"

namespace vild::nets {

struct QValues {
  at::Tensor q1;  // [B]
  at::Tensor q2;  // [B]
};

/// twin Q-functions for SAC; parameters: q1.*, then q2.*
struct TwinQImpl : torch::nn::Module {
  TwinQImpl(int64_t obs_dim, int64_t act_dim, std::vector<int64_t> hidden = {100, 100},
            Activation act = Activation::kRelu);
  /// both Q-values of (obs [B, obs_dim], act [B, act_dim])
  QValues forward(const at::Tensor& obs, const at::Tensor& act);
  /// Q1 only (the SAC actor loss uses Q1, spec §3.4)
  at::Tensor q1(const at::Tensor& obs, const at::Tensor& act);
  /// the same for act [k B, act_dim] whose rows j, B + j, ... share obs[j] (antithetic
  /// batches): equal to forward(obs repeated k times, act) with one state projection per row
  QValues forward_shared_obs(const at::Tensor& obs, const at::Tensor& act);
  at::Tensor q1_shared_obs(const at::Tensor& obs, const at::Tensor& act);
  const Mlp& q1_net() const { return q1_; }
  const Mlp& q2_net() const { return q2_; }

 private:
  Mlp q1_{nullptr}, q2_{nullptr};
};
TORCH_MODULE(TwinQ);

}  // namespace vild::nets
