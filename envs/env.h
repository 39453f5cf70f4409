// envs/env.h: the environment interface of vild (torch-free).
//
// An Env follows gym 0.10.5 semantics (see ../shared/docs/env_spec.md) with one change: the time
// limit is reported as `truncated`, separately from a real termination. Environments write into
// caller-owned buffers and never allocate while stepping.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "envs/rng.h"

namespace vild::envs {

/// static description of an environment
struct EnvSpec {
  std::string id;                // gym id, e.g. "HalfCheetah-v2"
  int obs_dim = 0;
  int act_dim = 0;
  std::vector<float> act_low;    // action bounds (gym's action_space), act_dim entries
  std::vector<float> act_high;
  int max_episode_steps = 1000;  // gym TimeLimit
  double dt = 0.0;               // simulated seconds per env step
  int frame_skip = 1;
  std::string backend;           // "mujoco", "box2d" or "analytic"
  double reward_threshold = 0.0; // gym's registered threshold (NaN when gym has none)
};

/// what one step reports
struct StepResult {
  double reward = 0.0;
  bool terminated = false;  // the MDP ended (falling, landing, crashing...)
  bool truncated = false;   // the time limit was reached (and the episode did not terminate)
  bool unstable = false;    // the simulator became unstable; the episode was ended (truncated)
};

/// an environment with gym 0.10.5 semantics; not thread-safe, one instance per thread
class Env {
 public:
  explicit Env(EnvSpec spec) : spec_(std::move(spec)) {}
  virtual ~Env() = default;
  Env(const Env&) = delete;
  Env& operator=(const Env&) = delete;

  const EnvSpec& spec() const { return spec_; }

  /// gym's env.seed(s): reseeds the env's random stream exactly as gym.utils.seeding does
  void seed(uint64_t seed) { rng_.seed_gym(seed); }

  /// gym's reset(); with a seed, seed(seed) first. Writes obs_dim floats into obs.
  void reset(float* obs, std::optional<uint64_t> seed = std::nullopt);

  /// gym's step(action): reads act_dim floats, writes obs_dim floats. The step after which
  /// the time limit is reached reports truncated = true (unless it also terminated).
  StepResult step(const float* action, float* obs);

  /// steps taken in the current episode
  int elapsed_steps() const { return elapsed_; }
  /// episodes ended because the simulation became unstable, since construction
  int64_t unstable_count() const { return unstable_count_; }
  /// the env's random stream (numpy RandomState compatible)
  NumpyRandom& rng() { return rng_; }

  /// the env's last observation in full (double) precision, as gym returns it
  const std::vector<double>& last_obs() const { return obs_; }

 protected:
  /// draw the initial state from rng and write the observation (obs_dim doubles)
  virtual void reset_impl(NumpyRandom& rng, double* obs) = 0;
  /// one gym step (frame_skip physics steps); writes obs, returns reward and termination
  virtual StepResult step_impl(const float* action, double* obs) = 0;

 private:
  EnvSpec spec_;
  NumpyRandom rng_;
  std::vector<double> obs_;
  int elapsed_ = 0;
  int64_t unstable_count_ = 0;
};

/// options when making an env (room for variants without changing the factory signature)
struct EnvOptions {
  /// env-specific variant flags, e.g. {"cfrc", "B"} for Ant/Humanoid's contact-force snapshot
  std::vector<std::pair<std::string, std::string>> flags;
  /// value of a flag or `fallback` when it is not set
  std::string get(const std::string& key, const std::string& fallback) const;
};

}  // namespace vild::envs
