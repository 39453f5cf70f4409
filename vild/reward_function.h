// vild/reward_function.h: where trainers get their rewards from.
//
// Plain RL uses the environment's reward; imitation methods relabel every batch with their
// learned reward, so the trainers are the same for both.
#pragma once

#include <ATen/core/Tensor.h>

#include <functional>
#include <utility>

#include "vild/transition.h"

namespace vild {

class RewardFunction {
 public:
  virtual ~RewardFunction() = default;
  /// rewards [B] float32 for a batch, without gradient
  virtual at::Tensor reward(const TransitionBatch& batch) = 0;
};

/// a RewardFunction computed by a function (the learners' learned rewards, tests' rewards)
class FunctionReward final : public RewardFunction {
 public:
  explicit FunctionReward(std::function<at::Tensor(const TransitionBatch&)> f) : f_(std::move(f)) {}
  at::Tensor reward(const TransitionBatch& batch) override { return f_(batch); }

 private:
  std::function<at::Tensor(const TransitionBatch&)> f_;
};

/// the environment's own reward, as stored in the buffer
class EnvReward final : public RewardFunction {
 public:
  at::Tensor reward(const TransitionBatch& batch) override { return batch.reward; }
};

}  // namespace vild
