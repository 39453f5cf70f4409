// nets/value_net.h: the reference's Value (spec §1.2): MLP -> scalar with a 0.1-scaled head.
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include <cstdint>
#include <vector>

#include "nets/mlp.h"

namespace vild::nets {

/// V(s) for TRPO/PPO; forward returns [B]
struct ValueNetImpl : torch::nn::Module {
  ValueNetImpl(int64_t in_dim, std::vector<int64_t> hidden = {100, 100},
               Activation act = Activation::kTanh);
  at::Tensor forward(const at::Tensor& obs);
  const Mlp& mlp() const { return mlp_; }

 private:
  Mlp mlp_{nullptr};
};
TORCH_MODULE(ValueNet);

}  // namespace vild::nets
