// nets/module_utils.h: flat parameter vectors and target-network updates.
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/nn/module.h>

#include <cstdint>

namespace torch::optim {
class Adam;
}  // namespace torch::optim

namespace vild::nets {

/// number of scalar parameters of a module
int64_t num_parameters(const torch::nn::Module& m);

/// all parameters flattened and concatenated in registration order (detached copy)
at::Tensor flat_parameters(const torch::nn::Module& m);

/// writes a flat vector (as produced by flat_parameters) back into the parameters
void set_flat_parameters(torch::nn::Module& m, const at::Tensor& flat);

/// the parameters' .grad flattened in registration order (zeros where a grad is undefined)
at::Tensor flat_gradients(const torch::nn::Module& m);

/// While alive, keeps the global CPU generator's state: on destruction it is restored, so building
/// a module (whose init draws from it) inside the scope does not move the global random stream.
class GlobalRngGuard {
 public:
  GlobalRngGuard();
  ~GlobalRngGuard();
  GlobalRngGuard(const GlobalRngGuard&) = delete;
  GlobalRngGuard& operator=(const GlobalRngGuard&) = delete;

 private:
  at::Tensor state_;
};

/// target <- source, parameters and buffers (the modules must have the same structure)
void hard_update(torch::nn::Module& target, const torch::nn::Module& source);

/// target <- (1 - tau) target + tau source (polyak averaging, spec §3.4)
void soft_update(torch::nn::Module& target, const torch::nn::Module& source, double tau);

/// one step of `optim`, equivalent to optim.step() (same formulas, same state objects: the
/// optimiser's exp_avg / exp_avg_sq / step, so checkpoints and later optim.step() calls are
/// unaffected) but as one fused pass per parameter over raw float32 memory instead of ~8 ATen
/// ops plus two state look-ups per parameter (the small nets of the reference make Adam's
/// per-op overhead a large part of an update). Falls back to optim.step() for amsgrad and for
/// parameters that are not contiguous float32 CPU tensors. Agrees with optim.step() to float
/// rounding (tests/nets/critics_test.cc).
void adam_step(torch::optim::Adam& optim);
/// the same for the given parameters of the optimizer only (the others untouched): what
/// adam_step does to them, bit for bit. Safe to call concurrently on disjoint parameter sets
/// once every state exists (adam_prepare).
void adam_step(torch::optim::Adam& optim, const std::vector<at::Tensor>& params);
/// creates the Adam state (step 0, zero moments) of every parameter that has none yet, as the
/// first step would
void adam_prepare(torch::optim::Adam& optim);

}  // namespace vild::nets
