// envs/mujoco/replay_check.h: one-step replay of recorded MuJoCo transitions (env_spec.md 0.7).
//
// For each recorded transition (obs_t, a_t, obs_{t+1}) the state is rebuilt from obs_t (positions
// absent from the observation, x or x/y, are set to 0; Reacher's angles come from atan2), the env
// is stepped once with a_t and the result is compared with obs_{t+1}. The report gives
// per-dimension and per-block error statistics next to the mean one-step change |obs_{t+1} - obs_t|
// of each dimension, which is the scale an error must be small against. Reward checks where the
// reward is reproducible are added. Torch-free and HDF5-free: callers load the arrays.
#pragma once

#include <string>
#include <vector>

#include "envs/env.h"

namespace vild::envs {

/// recorded transitions, row-major; row t+1 follows row t unless masks[t] == 0 (episode end)
struct RecordedData {
  int rows = 0;
  int state_dim = 0;
  int action_dim = 0;
  std::vector<double> states;   // [rows, state_dim]
  std::vector<double> actions;  // [rows, action_dim], as recorded (see ActionSpace)
  std::vector<double> masks;    // [rows], 0 on the last step of an episode
  std::vector<double> rewards;  // [rows] or empty (no reward checks)
};

/// how the recorded actions relate to the env's action space
enum class ActionSpace {
  kAuto,        // raw when every bound is 1; otherwise whichever of raw/normalised replays better
  kRaw,         // the recorded value is the env action
  kNormalised,  // recorded in [-1, 1]: env action = low + (a + 1) / 2 * (high - low)
};

struct ReplayOptions {
  EnvOptions env;  // e.g. {{"cfrc", "A"}}
  ActionSpace action_space = ActionSpace::kAuto;
  /// clip the (rescaled) action to the env bounds before stepping. The VILD files record the
  /// unclipped policy output while the env received the clipped action: their rewards match only
  /// the clipped control cost. Physics is the same either way for ctrllimited actuators.
  bool clip_actions = true;
  /// gym computes "before" reward terms (Ant's torso x, Humanoid's COM, Reacher's distance) from
  /// derived data left stale by the previous step. With this set, the body positions left by the
  /// replay of row t-1 (shifted to x = y = 0) stand in for them at row t, which makes those
  /// reward terms exact too; without it they come from the fresh mj_forward of the rebuild.
  bool stale_derived = true;
  int max_rows = -1;  // replay at most this many rows (-1: all)
  /// the action taking states[t] to states[t+1] is actions[t + action_offset] (and the reward
  /// rewards[t + action_offset]); some files are recorded one step late (docs/envs.md)
  int action_offset = 0;
  int auto_probe_rows = 200;  // rows used by kAuto to compare raw and normalised
};

/// error statistics of one observation dimension or a block of dimensions
struct ErrorStats {
  double mean_abs_err = 0.0;  // mean over compared rows of |replayed - recorded|
  double max_abs_err = 0.0;
  double mean_abs_change = 0.0;  // mean of |obs_{t+1} - obs_t| (the scale of a one-step change)
  /// mean_abs_err / mean_abs_change (0 when there is no change)
  double relative() const { return mean_abs_change > 0 ? mean_abs_err / mean_abs_change : 0.0; }
};

/// a named range [begin, end) of observation dimensions
struct ObsBlock {
  std::string name;  // e.g. "qpos", "qvel", "cfrc_ext"
  int begin = 0;
  int end = 0;
  bool is_state = false;  // holds qpos/qvel entries (can seed the replay)
  ErrorStats stats;       // averaged over the block's dimensions (max: over them)
};

/// a reward check: recorded value vs what the env/identity gives
struct RewardCheck {
  std::string name;         // "reward_replay", "reacher_identity", "forward_sum"
  std::string description;  // what is compared
  int count = 0;            // compared items (rows or episodes)
  double mean_abs_err = 0.0;
  double max_abs_err = 0.0;
  double mean_abs_value = 0.0;  // mean |recorded| (scale)
};

struct ReplayReport {
  std::string env_id;
  std::string cfrc;                         // "A", "B" or "" (env without contact forces)
  bool actions_normalised = false;          // the recorded actions were rescaled from [-1, 1]
  bool actions_clipped = false;             // ... and clipped to the env bounds (ReplayOptions)
  double frac_actions_out_of_bounds = 0.0;  // recorded (rescaled) entries outside the bounds
  double auto_raw_error = -1.0;             // kAuto only: state error of the probe with raw actions
  double auto_normalised_error = -1.0;
  int rows = 0;                  // rows in the data
  int compared = 0;              // transitions replayed and compared
  int skipped_episode_end = 0;   // mask_t == 0 (or the last row)
  int skipped_unseedable = 0;    // obs_t cannot seed the replay (a clipped velocity)
  int skipped_unstable = 0;      // the replayed step was unstable
  std::vector<ErrorStats> dims;  // per observation dimension
  std::vector<ObsBlock> blocks;  // named parts of the observation
  ErrorStats state;              // all state blocks together
  std::vector<RewardCheck> rewards;
};

/// env ids replay_check supports (the MuJoCo envs of env_spec.md)
std::vector<std::string> replay_check_env_ids();

/// replays every transition of `data` in env `env_id`; throws std::invalid_argument on an
/// unsupported id or arrays whose shapes do not match the env
ReplayReport replay_check(const std::string& env_id, const RecordedData& data,
                          const ReplayOptions& opts = {});

/// human-readable report: blocks, state summary and reward checks (and per-dim rows if asked)
std::string format_replay_report(const ReplayReport& report, bool per_dim = false);

}  // namespace vild::envs
