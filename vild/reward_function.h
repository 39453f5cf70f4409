// vild/reward_function.h: where trainers get their rewards from.
//
// Plain RL uses the environment's reward; imitation methods relabel every batch with their
// learned reward, so the trainers are the same for both.
#pragma once

#include <ATen/core/Tensor.h>

#include "vild/transition.h"

namespace vild {

class RewardFunction {
 public:
  virtual ~RewardFunction() = default;
  /// rewards [B] float32 for a batch, without gradient
  virtual at::Tensor reward(const TransitionBatch& batch) = 0;
};

/// the environment's own reward, as stored in the buffer
class EnvReward final : public RewardFunction {
 public:
  at::Tensor reward(const TransitionBatch& batch) override { return batch.reward; }
};

}  // namespace vild
