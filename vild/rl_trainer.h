// vild/rl_trainer.h: the interface of the RL trainers (TRPO, PPO, SAC in algorithms/rl/).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <utility>

#include <ATen/core/Tensor.h>

#include "vild/error.h"
#include "vild/metrics.h"
#include "vild/replay_buffer.h"
#include "vild/reward_function.h"

namespace torch::serialize {
class OutputArchive;
class InputArchive;
}  // namespace torch::serialize

namespace vild {

class TaskPool;

/// the rest of an update that RlTrainer::start_update_on has started (maybe running on the
/// trainer's update threads): finish() waits for it and returns the update's metrics. One that
/// is never finished is waited for when it goes (its error, if any, is then dropped).
class PendingUpdate {
 public:
  explicit PendingUpdate(std::function<Metrics()> rest) : rest_(std::move(rest)) {}
  PendingUpdate(PendingUpdate&& other) noexcept : rest_(std::exchange(other.rest_, nullptr)) {}
  PendingUpdate(const PendingUpdate&) = delete;
  PendingUpdate& operator=(const PendingUpdate&) = delete;
  PendingUpdate& operator=(PendingUpdate&&) = delete;
  ~PendingUpdate() {
    if (!rest_) return;
    try {
      rest_();
    } catch (...) {
    }
  }
  Metrics finish() {
    VILD_CHECK(rest_ != nullptr, "PendingUpdate::finish: the update was already finished");
    const std::function<Metrics()> rest = std::exchange(rest_, nullptr);
    return rest();
  }

 private:
  std::function<Metrics()> rest_;
};

/// How a trainer wants its data. Actions live in the policy's normalised space: the loop
/// multiplies them by the env's |act_high| (symmetric bounds) before stepping, as the reference's
/// NormalizeGymWrapper does.
class RlTrainer {
 public:
  virtual ~RlTrainer() = default;

  /// "trpo", "ppo" or "sac"
  virtual std::string name() const = 0;
  /// true: the loop fills the buffer with whole episodes (>= batch_size rows), calls update()
  /// and clears the buffer; false: the loop calls update() every env step after warm-up
  virtual bool on_policy() const = 0;
  /// on-policy: minimum rows per update; off-policy: minibatch size
  virtual int64_t batch_size() const = 0;

  /// actions [N, act_dim] for observations [N, obs_dim] (no gradient); deterministic = the
  /// greedy action used for evaluation
  virtual at::Tensor act(const at::Tensor& obs, bool deterministic) = 0;

  /// a frozen copy of the greedy policy (observations [N, obs_dim] -> actions, no gradient) that
  /// later updates do not change, so another thread can evaluate it while training goes on. It
  /// stays valid until the next greedy_snapshot() call (which reuses its storage). Empty (the
  /// default): not supported, the loop evaluates with act(obs, true) in place.
  using GreedyPolicy = std::function<at::Tensor(const at::Tensor&)>;
  virtual GreedyPolicy greedy_snapshot() { return {}; }
  /// one update from the buffer with rewards from `reward`
  virtual Metrics update(ReplayBuffer& buffer, RewardFunction& reward) = 0;
  /// off-policy: one update on an explicit batch with rewards from `reward` (the loop passes the
  /// minibatch the reward learner has just used, as the reference does, spec §2.4 step 7)
  virtual Metrics update_on(const TransitionBatch& /*batch*/, RewardFunction& /*reward*/) {
    throw Error(name() + ": update_on(batch) is for off-policy trainers");
  }

  /// off-policy: update_on(batch, reward) in two parts. The first runs here and ends with the
  /// trainer's entropy_coef() at its new value; the rest may run on the update threads until
  /// the returned PendingUpdate's finish() (SAC: the relabelling with `reward` too, so batch
  /// and reward must outlive it). Meanwhile the caller may read entropy_coef() but
  /// nothing else of the trainer, and must change nothing the update reads: the train loop runs
  /// the reward learner's next steps that need only the temperature there
  /// (RewardLearner::prepare_next_update). The results are update_on's. The default runs all
  /// of update_on here.
  virtual PendingUpdate start_update_on(const TransitionBatch& batch, RewardFunction& reward) {
    Metrics m = update_on(batch, reward);
    return PendingUpdate([m] { return m; });
  }

  /// off-policy, optional: starts the parts of update_on(batch) that do not depend on the
  /// rewards (SAC: the target's, the critics' and the actor's forward passes) on the trainer's
  /// update threads, so that they overlap with the reward learner's update of the same batch; the
  /// next update_on(batch) uses them (another batch: they are dropped). The results are the same
  /// with and without it, and on any number of threads. The reward learner may read the trainer
  /// meanwhile (entropy_coef, log_prob) but must not change it.
  virtual void prepare_update_on(const TransitionBatch& /*batch*/) {}
  /// the trainer's update threads (TRPO and SAC: `update_threads`; nullptr: none), which a
  /// reward learner may use for independent pieces of its own update (VILD's reward loss beside
  /// its gradient penalty). Tasks on it must not change the trainer and must end before the
  /// learner's update returns.
  virtual TaskPool* update_pool() { return nullptr; }
  /// the entropy coefficient (TRPO/PPO: constant; SAC: the learned temperature)
  virtual double entropy_coef() const = 0;
  /// log pi(a|s) [B] under the current policy, no gradient (AIRL's discriminator needs it)
  virtual at::Tensor log_prob(const at::Tensor& obs, const at::Tensor& act) = 0;

  /// reseeds the trainer's own random stream (action sampling), e.g. for demonstration collection
  virtual void seed_sampler(uint64_t seed) = 0;

  /// all nets, targets, optimisers and scalars needed to resume exactly
  virtual void save(torch::serialize::OutputArchive& archive) const = 0;
  virtual void load(torch::serialize::InputArchive& archive) = 0;
};

}  // namespace vild
