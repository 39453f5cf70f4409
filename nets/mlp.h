// nets/mlp.h: the multilayer perceptron every network of the reference is built from (spec §0.1).
//
// MLP(h1, h2, act) = Linear -> act -> Linear -> act [-> output head without activation].
// Hidden layers keep torch's default Linear init (identical to PyTorch's); an output head gets the
// reference's head init (weight * 0.1, bias 0).
#pragma once

#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include <cstdint>
#include <string>
#include <vector>

namespace vild::nets {

enum class Activation { kTanh, kRelu };

/// "tanh" or "relu"; throws vild::Error otherwise
Activation parse_activation(const std::string& name);
std::string to_string(Activation act);
/// tanh for float32 CPU tensors through a vectorised kernel (autograd-aware); at::tanh otherwise.
/// Agrees with at::tanh to ~1e-7 (Debian's libtorch build has a scalar at::tanh; see
/// docs/training.md, "RL trainers: speed paths").
at::Tensor fast_tanh(const at::Tensor& x);

/// While alive (on this thread), fast_tanh computes the exact at::tanh and nets::linear /
/// nets::matmul (nets/linear.h) torch's own at::linear / at::mm instead of the Eigen kernels. The
/// greedy action uses it, so evaluation gives bit-for-bit the actions of the exported TorchScript
/// policy (which calls torch.tanh and torch's Linear): in chaotic envs such as HalfCheetah a 1e-7
/// difference changes an episode.
/// true while an ExactTorchOpsGuard is alive on this thread
bool exact_torch_ops();
class ExactTorchOpsGuard {
 public:
  ExactTorchOpsGuard();
  ~ExactTorchOpsGuard();
  ExactTorchOpsGuard(const ExactTorchOpsGuard&) = delete;
  ExactTorchOpsGuard& operator=(const ExactTorchOpsGuard&) = delete;

 private:
  bool previous_;
};
/// applies the activation elementwise
at::Tensor apply_activation(const at::Tensor& x, Activation act);

/// the reference's output-head init (spec §0.1): default init, then weight *= 0.1, bias = 0
void init_output_head(torch::nn::Linear& layer);

/// Linear layers with activations after each; optionally followed by an output head.
/// Parameters are registered in layer order: l0.weight, l0.bias, l1..., head.weight, head.bias.
struct MlpImpl : torch::nn::Module {
  /// hidden: widths of the hidden layers (may be empty); out_dim 0 = trunk only (the output is
  /// the last hidden activation); out_dim > 0 adds a head with the reference head init
  MlpImpl(int64_t in_dim, std::vector<int64_t> hidden, Activation act, int64_t out_dim = 0);

  at::Tensor forward(const at::Tensor& x);
  /// forward on rows [shared_i, rows_j] where `shared` [B, s] is repeated k = rows.size(0) / B
  /// times: equals forward(cat({shared.repeat({k, 1}), rows}, 1)) but projects `shared` through
  /// the first layer only once (SAC's antithetic batches share the state)
  at::Tensor forward_shared(const at::Tensor& shared, const at::Tensor& rows);

  int64_t in_dim() const { return in_dim_; }
  /// width of forward()'s output
  int64_t out_features() const;
  Activation activation() const { return act_; }
  /// the hidden layers in order (each followed by the activation)
  const std::vector<torch::nn::Linear>& hidden_layers() const { return layers_; }
  /// the output head, or an empty holder when out_dim was 0
  const torch::nn::Linear& head() const { return head_; }

 private:
  int64_t in_dim_;
  Activation act_;
  std::vector<torch::nn::Linear> layers_;
  torch::nn::Linear head_{nullptr};
};
TORCH_MODULE(Mlp);

}  // namespace vild::nets
