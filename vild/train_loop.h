// vild/train_loop.h: the env-stepping run of RL and every reward-learning imitation method
// (reference section 2.4), a RunBody of the shared run loop (vild/run_loop.h).
//
// On-policy trainers (TRPO, PPO): whole episodes are collected across the env pool until the
// buffer holds at least batch_size rows; then the reward learner (if any) makes its updates on
// the whole batch, the trainer makes one update, and the buffer is cleared. Off-policy (SAC):
// random actions for the first random_steps env steps, one reward update and one trainer update
// per env step from update_after on. Evaluation runs M greedy episodes on separate envs every E
// env steps, before any update at that step (so step 0 evaluates the untrained policy); InfoGAIL's
// latent contexts (vild/latent_contexts.h) are a piece of this body.
//
// progress.csv columns: step, wall_s, eval_return_mean, eval_return_se, eval_return_min,
// eval_return_max, train_return_mean, episodes, updates, steps_per_s, entropy_coef, then
// ctx_return_c0..c{K-1} (InfoGAIL) and the reward learner's progress_columns().
#pragma once

#include <cstdint>
#include <memory>

#include "vild/greedy_eval.h"
#include "vild/metrics.h"
#include "vild/run_loop.h"

namespace vild {

class RlTrainer;
class RewardLearner;
class TimeAccount;
struct TransitionBatch;

/// the reward learner's `k` updates on `agent` at total step `step` (the last one's metrics),
/// timed into `times` as reward_update with their parts
Metrics timed_reward_updates(RewardLearner& learner, RlTrainer& trainer, const TransitionBatch& agent,
                             int k, int64_t step, TimeAccount& times);

/// one off-policy update with a reward learner on the minibatch `batch`, the train loop's
/// schedule (and `vild bench vild`'s): the trainer's reward-free passes (prepare_update_on)
/// beside the learner's `k` updates, then the trainer's update on the relabelled batch
/// (start_update_on) with the first part of the learner's next update beside it
/// (prepare_next_update; a learner without one: update_on alone). Returns the trainer's and the
/// learner's metrics with the batch's reward range; `times` gets reward_update and rl_update
/// with their parts
Metrics off_policy_reward_and_rl_update(RlTrainer& trainer, RewardLearner& learner,
                                        const TransitionBatch& batch, int k, int64_t step,
                                        TimeAccount& times);

struct TrainConfig : RunConfig {
  // RunConfig: steps are env steps over all envs of the pool; eval_every 0 = max(1, steps / 1000)
  // as the reference
  int num_envs = 1;  // training envs in the pool (the reference uses 1)
  /// false (reference): the time limit ends the episode as a true terminal (mask 0);
  /// true: truncated episodes are bootstrapped from the final observation
  bool bootstrap_truncation = false;
  int64_t random_steps = 10000;  // off-policy: uniform random actions while step < this
  int64_t update_after = 1000;   // off-policy: first update at this step
  int64_t replay_capacity = 1000000;
  bool save_buffer = true;  // off-policy: keep the replay buffer in checkpoints (exact resume)
};

class TrainLoop {
 public:
  /// learner may be null (plain RL with the env's reward)
  TrainLoop(TrainConfig config, RlTrainer& trainer, RewardLearner* learner, RunDir run_dir);
  ~TrainLoop();

  /// runs to config.steps; with resume, continues from run_dir's latest checkpoint
  TrainSummary run(bool resume);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vild
