// vild/collect.h: making demonstrations of diverse quality (reference_spec 7.1-7.2).
//
// For each noise level separately, everything is reseeded with the same seed (so every level
// starts from the same initial-state sequence), whole episodes are collected on the env pool until
// at least `pairs` rows, and one HDF5 file per level is written in the authors' layout with the
// provenance attributes. The stored action is the noisy action u, unclipped, in the normalised
// space [-1, 1]; the env executes clip(u, -1, 1) mapped to its bounds. Stored states are the states
// at which the actions were taken ("s_t"), or (CollectConfig::state_convention "s_t+1") the states
// they led to, as in the authors' LunarLander files.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "vild/demonstrations.h"

namespace vild {

class RlTrainer;

/// the expert being perturbed: actions for every env of the pool at once
class ExpertPolicy {
 public:
  virtual ~ExpertPolicy() = default;
  /// a description for the files' `expert` attribute
  virtual std::string describe() const = 0;
  /// reseed the expert's own randomness (stochastic actions) at the start of a level
  virtual void seed(uint64_t /*seed*/) {}
  /// env i started a new episode
  virtual void reset_env(int /*i*/) {}
  /// obs [n, obs_dim] -> normalised actions [n, act_dim]
  virtual void act(const float* obs, int n, int obs_dim, int act_dim, float* actions) = 0;
  /// gym's LunarLander heuristic can take perturbed PD gains (the `gains` noise model)
  virtual bool supports_gains() const { return false; }
  /// sets env i's angle gains for the next act() (only when supports_gains())
  virtual void set_gains(int /*i*/, double /*angle_kp*/, double /*angle_kd*/) {}
};

/// gym's heuristic controller of a Box2D env, one per env of the pool
std::unique_ptr<ExpertPolicy> make_heuristic_expert(const std::string& env_id, int num_envs);
/// a trained policy (stochastic by default, as the reference's experts; deterministic = greedy)
std::unique_ptr<ExpertPolicy> make_trainer_expert(RlTrainer& trainer, bool deterministic,
                                                  std::string description);

struct CollectConfig {
  std::string env_id;
  std::string noise = "normal";    // normal | sdntn | gains
  std::vector<double> levels = {0.01, 0.05, 0.1, 0.25, 0.4, 0.6, 0.7, 0.8, 0.9, 1.0};
  int64_t pairs = 1000;            // at least this many rows per level (whole episodes)
  uint64_t seed = 1;
  int num_envs = 1;
  int threads = 1;
  std::string out_dir;
  bool progress = false;
  /// the state stored beside a_t: "s_t" (the state it was chosen in) or "s_t+1" (the state it
  /// led to, the last one of an episode its terminal state), which is how the authors' LunarLander
  /// files pair them (reference_spec section 7.2); written as the file's state_convention
  std::string state_convention = kStateConventionSt;
};

struct CollectedLevel {
  double level = 0;
  std::string path;
  int64_t rows = 0, episodes = 0;
  double mean_return = 0;
};

/// collects and writes every level; returns one entry per level
std::vector<CollectedLevel> collect_demonstrations(const CollectConfig& config, ExpertPolicy& expert);

/// the authors' file name: <env>_TRAJ-N<pairs>_<noise><level %.2f>.h5
std::string demo_file_name(const std::string& env_id, int64_t pairs, const std::string& noise,
                           double level);

}  // namespace vild
