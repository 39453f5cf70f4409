// vild/reward_learner.h: the interface of the imitation methods that learn a reward (VILD, GAIL,
// AIRL, VAIL, ME-IRL, InfoGAIL). They plug into the same training loop as plain RL: the loop
// calls update() with agent data and the RL trainer reads rewards from reward_function().
#pragma once

#include <string>
#include <vector>

#include <ATen/core/Tensor.h>

#include "vild/metrics.h"
#include "vild/reward_function.h"
#include "vild/transition.h"

namespace torch::serialize {
class OutputArchive;
class InputArchive;
}  // namespace torch::serialize

namespace vild {

class RlTrainer;

class RewardLearner {
 public:
  virtual ~RewardLearner() = default;

  /// "vild", "gail", ...
  virtual std::string name() const = 0;
  /// reward-network updates per RL update: the reference's d_step (5 on-policy, 1 off-policy)
  virtual int updates_per_rl_update(bool on_policy) const { return on_policy ? 5 : 1; }
  /// called once before training (e.g. VILD's behaviour-cloning pre-training of q_psi)
  virtual Metrics pretrain() { return {}; }
  /// one reward update against agent data (on-policy: the whole batch; off-policy: the SAC
  /// minibatch); total_step drives schedules such as VILD's q_step
  virtual Metrics update(const TransitionBatch& agent, RlTrainer& trainer, int64_t total_step) = 0;
  /// optional, off-policy: the first part of the next update(), one that reads neither its
  /// agent batch nor the RL trainer (but its entropy_coef()) and changes nothing the trainer's
  /// update reads, reward_function() included, which the trainer may call on its update
  /// threads meanwhile (VILD: the first q_psi and omega steps, which leave the reward net as it
  /// is and only read it). The train loop calls it while the
  /// trainer's update of the last batch runs (RlTrainer::start_update_on); the next update()
  /// then goes on from there. Bit for bit the results of update() alone, and a checkpoint taken
  /// in between keeps the prepared part (save/load).
  virtual void prepare_next_update(RlTrainer& /*trainer*/) {}
  /// whether prepare_next_update does anything (else the loop runs the trainer's update alone)
  virtual bool prepares_next_update() const { return false; }
  /// the learned reward the RL trainer is fed
  virtual RewardFunction& reward_function() = 0;
  /// optional perturbation of the executed actions [N, act_dim] in place (VILD's Sigma_k)
  virtual void perturb_executed_actions(at::Tensor& /*actions*/) {}
  /// InfoGAIL (spec §2.4 step 3, §4.8): K > 0 latent contexts. The loop then draws one context
  /// c ~ Uniform{0..K-1} per training episode, appends its one-hot to the observations the
  /// policy, the buffer (obs and next_obs) and the learner see, stores c in TransitionBatch::ids,
  /// and evaluates every context. 0: no contexts.
  virtual int context_dim() const { return 0; }

  /// extra progress.csv columns and their current values (e.g. VILD's cov_k0, cov_k1, ...)
  virtual std::vector<std::string> progress_columns() const { return {}; }
  virtual std::vector<double> progress_values() const { return {}; }
  /// extra summary.json entries (JSON text of an object, merged into the summary)
  virtual std::string summary_json() const { return "{}"; }
  /// lines printed at the end of a run (e.g. VILD's estimated covariances against the truth)
  virtual std::string final_report() const { return ""; }

  virtual void save(torch::serialize::OutputArchive& archive) const = 0;
  virtual void load(torch::serialize::InputArchive& archive) = 0;
};

}  // namespace vild
