// algorithms/rl/gaussian_on_policy.h: what TRPO and PPO share (reference_spec 3.2-3.3): a
// Gaussian policy with a free log-std vector and tanh-bounded mean, a value net with its Adam
// optimiser, the trainer's random stream, and the buffer-to-batch update wrapper.
#pragma once

#include <ATen/core/Generator.h>
#include <ATen/core/Tensor.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "nets/gaussian_policy.h"
#include "nets/value_net.h"
#include "vild/rl_trainer.h"

namespace torch::optim {
class Adam;
}  // namespace torch::optim

namespace vild::algo {

class GaussianOnPolicyTrainer : public RlTrainer {
 public:
  GaussianOnPolicyTrainer(int obs_dim, int act_dim, const std::vector<int64_t>& hidden,
                          nets::Activation activation, double log_std_init, double value_lr,
                          uint64_t seed);
  ~GaussianOnPolicyTrainer() override;

  bool on_policy() const override { return true; }
  /// stochastic action, or the tanh-bounded mean when deterministic
  at::Tensor act(const at::Tensor& obs, bool deterministic) override;
  at::Tensor log_prob(const at::Tensor& obs, const at::Tensor& act) override;
  GreedyPolicy greedy_snapshot() override;
  void seed_sampler(uint64_t seed) override { gen_.set_current_seed(seed); }
  /// one update on buffer.all() (time order, whole episodes) with relabelled rewards; does not
  /// clear the buffer
  Metrics update(ReplayBuffer& buffer, RewardFunction& reward) override;
  /// the same on an explicit batch (rewards [N] already relabelled)
  virtual Metrics update_batch(const TransitionBatch& batch, const at::Tensor& rewards) = 0;

  nets::GaussianPolicy& policy() { return policy_; }
  nets::ValueNet& value() { return value_; }
  /// the value net's Adam (the tests' autograd oracle of an update steps it too)
  torch::optim::Adam& value_optimizer() { return *value_optim_; }
  int64_t num_updates() const { return updates_; }
  /// the trainer's random stream (minibatch shuffles, action noise)
  at::Generator& generator() { return gen_; }

 protected:
  /// policy, value, value optimiser, random stream and update counter (keys "policy", "value",
  /// "value_optim", "rng", "updates")
  void save_common(torch::serialize::OutputArchive& archive) const;
  void load_common(torch::serialize::InputArchive& archive);

  nets::GaussianPolicy policy_{nullptr};
  nets::ValueNet value_{nullptr};
  std::unique_ptr<torch::optim::Adam> value_optim_;
  at::Generator gen_;
  int64_t updates_ = 0;
  nets::GaussianPolicy snapshot_{nullptr};  // greedy_snapshot()'s copy, built on first use
};

}  // namespace vild::algo
