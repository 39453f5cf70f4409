// algorithms/il/discriminator_learner.h: the shared frame of the reference's IRL baselines
// (ME-IRL, GAIL, AIRL, VAIL, InfoGAIL; reference_spec §4): one update() = one
// update_discriminator call, i.e. a fresh uniform demo minibatch (randperm[:B], §4.1) as the
// "real" rows and the agent batch as the "fake" rows, one optimiser step; the RL trainer reads
// the learned reward through reward_function().
#pragma once

#include <ATen/core/Generator.h>
#include <ATen/core/Tensor.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "algorithms/il/il_common.h"
#include "nets/reward_net.h"
#include "vild/reward_learner.h"

namespace torch::nn {
class Module;
}  // namespace torch::nn
namespace torch::optim {
class Optimizer;
class Adam;
}  // namespace torch::optim

namespace vild::algo {

/// "auto" resolves to the method's default reward output: bce -> softplus (or, with bce_negative,
/// log sigmoid(-f)); linear -> the bounded 5 sigmoid(f)
RewardOutput bce_reward_output(bool bce_negative);

class DiscriminatorLearner : public RewardLearner {
 public:
  DiscriminatorLearner(std::string name, DemoTensors demos, const IlCommonConfig& common,
                       const std::string& algo, const std::string& env_id);
  ~DiscriminatorLearner() override;

  std::string name() const override { return name_; }
  int updates_per_rl_update(bool on_policy) const override { return on_policy ? common_.d_step : 1; }
  /// checks the agent batch's dims, draws the demo minibatch and calls step()
  Metrics update(const TransitionBatch& agent, RlTrainer& trainer, int64_t total_step) override;
  RewardFunction& reward_function() override { return reward_fn_; }
  void save(torch::serialize::OutputArchive& archive) const override;
  void load(torch::serialize::InputArchive& archive) override;

  /// the learned reward of a batch [B] without gradient
  virtual at::Tensor reward(const TransitionBatch& batch) = 0;

  const DemoTensors& demos() const { return demos_; }
  const ResolvedIlCommon& common() const { return common_; }
  at::Generator& generator() { return gen_; }

 protected:
  /// one discriminator step: real demo rows (s, a) and the agent batch (obs without contexts)
  virtual Metrics step(const at::Tensor& s_real, const at::Tensor& a_real,
                       const TransitionBatch& agent, RlTrainer& trainer, int64_t total_step) = 0;
  virtual void save_state(torch::serialize::OutputArchive& archive) const = 0;
  virtual void load_state(torch::serialize::InputArchive& archive) = 0;

  /// the gradient penalty of spec §4.3 with this run's lambda, mode and center
  at::Tensor penalty(const std::function<at::Tensor(const at::Tensor&)>& d, const at::Tensor& x_real,
                     const at::Tensor& x_fake);
  /// one step of `optim` on loss_fn() + penalty(d, x_real, x_fake): the penalty's rows drawn
  /// first, then the two graphs beside each other on the trainer's update threads
  /// (penalised_step; the same bits on any number of threads). loss_fn must not draw from gen_.
  PenalisedStep penalised_update(torch::optim::Optimizer& optim, const std::function<at::Tensor()>& loss_fn,
                                 const std::function<at::Tensor(const at::Tensor&)>& d,
                                 const at::Tensor& x_real, const at::Tensor& x_fake, RlTrainer& trainer);
  /// the agent's observations without InfoGAIL's one-hot context columns
  at::Tensor agent_states(const TransitionBatch& agent) const;

  static void save_sub(torch::serialize::OutputArchive& archive, const std::string& key,
                       const torch::nn::Module& m);
  static void save_sub(torch::serialize::OutputArchive& archive, const std::string& key,
                       const torch::optim::Optimizer& o);
  static void load_sub(torch::serialize::InputArchive& archive, const std::string& key,
                       torch::nn::Module& m);
  static void load_sub(torch::serialize::InputArchive& archive, const std::string& key,
                       torch::optim::Optimizer& o);

  std::string name_;
  DemoTensors demos_;
  ResolvedIlCommon common_;
  std::string algo_, env_id_;
  at::Generator gen_;
  FunctionReward reward_fn_;
};

/// The baselines whose discriminator is one RewardNet on [s, a] with its own Adam (ME-IRL, GAIL,
/// AIRL, InfoGAIL): the net, its optimiser, the reward transform, reward() and the checkpoint
/// entries "reward_net" and "optim". A derived constructor validates its options, then calls
/// init_reward_net.
class RewardNetLearner : public DiscriminatorLearner {
 public:
  using DiscriminatorLearner::DiscriminatorLearner;
  ~RewardNetLearner() override;
  /// reward_from_output(net(s, a), the method's transform), no gradient
  at::Tensor reward(const TransitionBatch& batch) override;
  nets::RewardNet& reward_net() { return net_; }
  RewardOutput reward_output() const { return output_; }

 protected:
  /// builds the net (the reference's init draws from the global generator here) and its Adam
  void init_reward_net(double clip, RewardOutput output);
  void save_state(torch::serialize::OutputArchive& archive) const override;
  void load_state(torch::serialize::InputArchive& archive) override;

  RewardOutput output_ = RewardOutput::kLinear;
  nets::RewardNet net_{nullptr};
  std::unique_ptr<torch::optim::Adam> optim_;
};

}  // namespace vild::algo
