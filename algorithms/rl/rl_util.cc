#include "algorithms/rl/rl_util.h"

#include <ATen/Functions.h>
#include <ATen/TensorOperators.h>
#include <ATen/ops/relu.h>
#include <c10/core/GradMode.h>
#include <torch/nn/modules/linear.h>
#include <torch/optim/adam.h>
#include <torch/optim/optimizer.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>

#include "nets/mlp_pass.h"
#include "nets/module_utils.h"
#include "vild/error.h"

namespace vild::algo {

namespace {

// one regression step of V on (x, target) with a hand-written backward pass (nets/mlp_pass.h):
// the value net is an Mlp (hidden layers + a 1-wide head), so the gradient is a few matmuls
double value_step(const nets::MlpImpl& mlp, torch::optim::Optimizer& optim, const at::Tensor& x,
                  const at::Tensor& target) {
  c10::NoGradGuard no_grad;
  const nets::MlpPass pass = nets::mlp_forward_cached(mlp, x);
  at::Tensor diff = pass.out.squeeze(1) - target;
  const double loss = diff.square().mean().item<double>();
  // d mean(diff^2) / d v = 2 diff / B
  nets::mlp_backward_to_grads(mlp, pass,
                              diff.mul_(2.0 / static_cast<double>(x.size(0))).unsqueeze(1));
  step_optimizer(optim);
  return loss;
}

}  // namespace

at::Tensor check_rewards(const at::Tensor& rewards, int64_t n, const std::string& who) {
  VILD_CHECK(rewards.defined() && rewards.numel() == n, who, ": the reward function returned ",
             rewards.defined() ? c10::str(rewards.sizes()) : std::string("an undefined tensor"),
             " for a batch of ", n, " rows (return one reward per row, shape [", n, "])");
  return rewards.detach().reshape({n}).to(at::kFloat);
}

GaeResult on_policy_advantages(nets::ValueNetImpl& value, const TransitionBatch& batch,
                               const at::Tensor& rewards, double gamma, double lambda,
                               bool bootstrap_truncated) {
  c10::NoGradGuard no_grad;
  const int64_t n = batch.size();
  at::Tensor r = check_rewards(rewards, n, "on-policy update");
  at::Tensor v, nv;
  if (bootstrap_truncated) {
    // one forward over [obs; next_obs]
    at::Tensor both = value.forward(at::cat({batch.obs, batch.next_obs}, 0));
    v = both.narrow(0, 0, n);
    nv = both.narrow(0, n, n);
  } else {
    v = value.forward(batch.obs);
  }
  GaeOptions opt;
  opt.gamma = gamma;
  opt.lambda = lambda;
  opt.bootstrap = bootstrap_truncated;
  return compute_gae(r, v, nv, batch.terminated, batch.truncated, opt);
}

void step_optimizer(torch::optim::Optimizer& optim) {
  if (auto* adam = dynamic_cast<torch::optim::Adam*>(&optim)) {
    nets::adam_step(*adam);
  } else {
    optim.step();
  }
}

void optimizer_step(torch::optim::Optimizer& optim, const at::Tensor& loss) {
  optim.zero_grad();
  loss.backward();
  step_optimizer(optim);
}

double fit_value(nets::ValueNetImpl& value, torch::optim::Optimizer& optim, const at::Tensor& obs,
                 const at::Tensor& returns, int epochs, int64_t minibatch, at::Generator& gen) {
  const int64_t n = obs.size(0);
  const at::Tensor target = returns.detach();
  double last = 0.0;
  for (int e = 0; e < epochs; ++e) {
    at::Tensor perm = at::randperm(n, gen, at::TensorOptions().dtype(at::kLong));
    // the epoch's rows in shuffled order once; minibatches are then contiguous slices
    const at::Tensor obs_p = obs.index_select(0, perm), target_p = target.index_select(0, perm);
    double sum = 0.0;
    int64_t count = 0;
    for (int64_t start = 0; start < n; start += minibatch) {
      const int64_t len = std::min(minibatch, n - start);
      const at::Tensor x = obs_p.narrow(0, start, len), y = target_p.narrow(0, start, len);
      sum += value_step(*value.mlp(), optim, x, y);
      ++count;
    }
    last = count > 0 ? sum / static_cast<double>(count) : 0.0;
  }
  return last;
}

void write_scalar(torch::serialize::OutputArchive& archive, const std::string& key, double value) {
  archive.write(key, at::full({1}, value, at::kDouble));
}

double read_scalar(torch::serialize::InputArchive& archive, const std::string& key) {
  at::Tensor t;
  archive.read(key, t);
  return t.item<double>();
}

}  // namespace vild::algo
