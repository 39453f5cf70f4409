// envs/mujoco/mujoco_envs.h: factories of the MuJoCo environments (one .cc per env).
#pragma once

#include <limits>
#include <memory>
#include <string>

#include "envs/mujoco/mujoco_env.h"

namespace vild::envs {

std::unique_ptr<Env> make_half_cheetah(const EnvOptions& opts);
std::unique_ptr<Env> make_hopper(const EnvOptions& opts);
std::unique_ptr<Env> make_walker2d(const EnvOptions& opts);
/// options: "cfrc" = "A" | "B" (default kDefaultCfrcVariant)
std::unique_ptr<Env> make_ant(const EnvOptions& opts);
/// options: "cfrc" = "A" | "B" (default kDefaultCfrcVariant)
std::unique_ptr<Env> make_humanoid(const EnvOptions& opts);
std::unique_ptr<Env> make_reacher(const EnvOptions& opts);
std::unique_ptr<Env> make_swimmer(const EnvOptions& opts);
std::unique_ptr<Env> make_inverted_pendulum(const EnvOptions& opts);

/// the EnvSpec of a MuJoCo env with symmetric action bounds (NaN threshold = gym has none)
inline EnvSpec make_mujoco_spec(const std::string& id, int obs_dim, int act_dim, float act_bound,
                                int max_episode_steps, double dt, int frame_skip,
                                double reward_threshold) {
  EnvSpec s;
  s.id = id;
  s.obs_dim = obs_dim;
  s.act_dim = act_dim;
  s.act_low.assign(static_cast<size_t>(act_dim), -act_bound);
  s.act_high.assign(static_cast<size_t>(act_dim), act_bound);
  s.max_episode_steps = max_episode_steps;
  s.dt = dt;
  s.frame_skip = frame_skip;
  s.backend = "mujoco";
  s.reward_threshold = reward_threshold;
  return s;
}

/// gym registers no reward threshold
inline constexpr double kNoRewardThreshold = std::numeric_limits<double>::quiet_NaN();

}  // namespace vild::envs
