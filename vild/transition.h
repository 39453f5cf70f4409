// vild/transition.h: a batch of transitions as tensors (rows = samples)
#pragma once

#include <ATen/core/Tensor.h>

namespace vild {

struct TransitionBatch {
  at::Tensor obs;         // [B, obs_dim] float32
  at::Tensor act;         // [B, act_dim] float32 (the policy's normalised action space)
  at::Tensor reward;      // [B] float32: env reward as stored (learned rewards relabel it)
  at::Tensor next_obs;    // [B, obs_dim] float32 (the true final observation at episode ends)
  at::Tensor terminated;  // [B] float32 0/1
  at::Tensor truncated;   // [B] float32 0/1 (time limit or unstable simulation)
  at::Tensor ids;         // [B] int64 (demonstrator, context...) or undefined when not stored
  int64_t size() const { return obs.defined() ? obs.size(0) : 0; }
};

}  // namespace vild
