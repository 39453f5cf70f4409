// algorithms/rl/rl_util.h: small pieces shared by the RL trainers (internal to algorithms/).
#pragma once

#include <ATen/core/Generator.h>
#include <ATen/core/Tensor.h>

#include <cstdint>
#include <string>

#include "algorithms/rl/gae.h"
#include "nets/value_net.h"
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
/// one may be partial); returns the mean minibatch loss of the last epoch. analytic: gradients by
/// a hand-written backward pass through the Mlp (same values as autograd, less overhead)
double fit_value(nets::ValueNetImpl& value, torch::optim::Optimizer& optim, const at::Tensor& obs,
                 const at::Tensor& returns, int epochs, int64_t minibatch, at::Generator& gen,
                 bool analytic = true);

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
