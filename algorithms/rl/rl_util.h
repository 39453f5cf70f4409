// algorithms/rl/rl_util.h: small pieces shared by the RL trainers (internal to algorithms/).
#pragma once

#include <ATen/core/Generator.h>
#include <ATen/core/Tensor.h>

#include <cstdint>
#include <string>

#include <c10/core/GradMode.h>

#include "algorithms/rl/gae.h"
#include "nets/module_utils.h"
#include "nets/value_net.h"
#include "vild/rl_trainer.h"
#include "vild/transition.h"

namespace torch::optim {
class Optimizer;
}  // namespace torch::optim
namespace torch::serialize {
class OutputArchive;
class InputArchive;
}  // namespace torch::serialize

namespace vild::algo {

/// V(obs) (and V(next_obs) when bootstrapping) without gradient, then GAE (spec §3.1)
GaeResult on_policy_advantages(nets::ValueNetImpl& value, const TransitionBatch& batch,
                               const at::Tensor& rewards, double gamma, double lambda,
                               bool bootstrap_truncated);

/// value regression mean((V(s) - R)^2) over `epochs` passes of shuffled minibatches (the last
/// one may be partial); returns the mean minibatch loss of the last epoch. The gradients come
/// from a hand-written backward pass through the Mlp (same values as autograd, less overhead;
/// tests compare it with an autograd oracle)
double fit_value(nets::ValueNetImpl& value, torch::optim::Optimizer& optim, const at::Tensor& obs,
                 const at::Tensor& returns, int epochs, int64_t minibatch, at::Generator& gen);

/// RlTrainer::greedy_snapshot() for a policy holder (GaussianPolicy, TanhGaussianPolicy): copies
/// `source` into `spare` (built on first use, without moving the global random stream) and
/// returns its greedy action
template <typename Policy>
RlTrainer::GreedyPolicy frozen_greedy_copy(Policy& spare, Policy& source) {
  if (!spare) {
    nets::GlobalRngGuard keep;  // the copy's random init must not move the global stream
    spare = Policy(source->options());
    for (auto& p : spare->parameters()) p.requires_grad_(false);
  }
  nets::hard_update(*spare, *source);
  return [s = spare](const at::Tensor& obs) mutable {
    c10::NoGradGuard no_grad;
    return s->greedy_action(obs);
  };
}

/// zero_grad, backward, step
void optimizer_step(torch::optim::Optimizer& optim, const at::Tensor& loss);

/// optim.step(), through nets::adam_step (one fused pass per parameter) when optim is an Adam
void step_optimizer(torch::optim::Optimizer& optim);

/// checks that a relabelled reward is a [N] vector and returns it as float32
at::Tensor check_rewards(const at::Tensor& rewards, int64_t n, const std::string& who);

/// scalars in archives
void write_scalar(torch::serialize::OutputArchive& archive, const std::string& key, double value);
double read_scalar(torch::serialize::InputArchive& archive, const std::string& key);

}  // namespace vild::algo
