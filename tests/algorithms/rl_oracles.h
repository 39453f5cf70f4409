// tests/algorithms/rl_oracles.h: the autograd versions of the RL updates whose runtime path is a
// hand-written forward/backward pass: TRPO's Fisher product, surrogate gradient and value
// regression, SAC's critic and actor gradients. Only the tests link them (tests/CMakeLists.txt):
// they are the oracle the hand-written passes are compared with, so that the trainers have one
// production path each and no option that chooses between two.
#pragma once

#include <ATen/core/Generator.h>
#include <ATen/core/Tensor.h>

#include <cstdint>
#include <vector>

#include "algorithms/rl/sac.h"
#include "algorithms/rl/trpo.h"
#include "nets/gaussian_policy.h"
#include "nets/value_net.h"
#include "vild/metrics.h"
#include "vild/transition.h"

namespace torch::optim {
class Optimizer;
}  // namespace torch::optim

namespace vild::algo::oracle {

/// GaussianFisher's F v by the reference's double-backward trick: the graph of J^T t (t a dummy
/// of ones) is built once, then J v = d/dt <J^T t, v> and J^T (M J v) come from autograd. The
/// arguments are GaussianFisher's; the policy's parameters must not change while it is in use.
class AutogradFisher {
 public:
  AutogradFisher(nets::GaussianPolicyImpl& policy, const at::Tensor& obs, double damping,
                 bool damping_bug, int64_t bug_rows = -1);
  at::Tensor operator()(const at::Tensor& v) const;

 private:
  int64_t n_, act_dim_, num_params_, bug_rows_;
  double damping_;
  bool bug_;
  std::vector<at::Tensor> params_;  // all but the log-std (the mean does not depend on it)
  at::Tensor m_, mu_, ones_, jt_;   // 1/sigma^2 and mu as [N*d_a], the dummy t, J^T t
};

/// fit_value (algorithms/rl/rl_util.h) with autograd's gradient of mean((V(s) - R)^2): the same
/// shuffles from `gen`, the same minibatches and optimiser steps
double fit_value(nets::ValueNetImpl& value, torch::optim::Optimizer& optim, const at::Tensor& obs,
                 const at::Tensor& returns, int epochs, int64_t minibatch, at::Generator& gen);

/// Trpo::update_batch with every gradient and Fisher product from autograd, on one thread. It
/// leaves `trpo` where update_batch would (policy, value net and its Adam, random stream) except
/// num_updates(), and returns the same metrics without the time/ ones.
Metrics trpo_update(Trpo& trpo, const TransitionBatch& batch, const at::Tensor& rewards);

/// Sac::update_batch with the critic, actor and temperature gradients from autograd, on one
/// thread. It draws the same noise from sac.generator(), leaves `sac` where update_batch would
/// (nets, targets, log alpha, optimisers) except num_updates(), and returns the same metrics
/// without the time/ ones.
Metrics sac_update(Sac& sac, const TransitionBatch& batch, const at::Tensor& rewards);

}  // namespace vild::algo::oracle
