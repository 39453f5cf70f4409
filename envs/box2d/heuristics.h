// envs/box2d/heuristics.h: gym's hand-written controllers for the Box2D envs
// (env_spec.md sections 10.10 and 11.10).
//
// Usage, one controller per env instance:
//   auto ctrl = make_heuristic("BipedalWalker-v2");
//   env->reset(obs, seed);  ctrl->reset();
//   while (...) { ctrl->act(obs, act);  env->step(act, obs); }
#pragma once

#include <memory>
#include <string>

namespace vild::envs {

/// a deterministic controller mapping observations to actions; may keep per-episode state
class HeuristicController {
 public:
  virtual ~HeuristicController() = default;
  /// the gym id the controller drives
  virtual const std::string& env_id() const = 0;
  /// start a new episode (call after each env reset)
  virtual void reset() = 0;
  /// the action (act_dim floats, within [-1, 1]) for the observation (obs_dim floats)
  virtual void act(const float* obs, float* action) = 0;
};

/// the PD gains of gym's LunarLander heuristic. The defaults are gym's; the reference's noisy
/// demonstrations (reference_spec 7.2) perturb the angle gains per step:
/// angle_kp = max(0, 0.5 - |n1_t|), angle_kd = max(0, 1.0 - |n2_t|).
struct LunarLanderGains {
  double angle_kp = 0.5;  // on (angle_targ - angle)
  double angle_kd = 1.0;  // on the angular velocity
  double hover_kp = 0.5;  // on (hover_targ - height)
  double hover_kd = 0.5;  // on the vertical velocity (the leg-contact override keeps gym's 0.5)
};

/// gym's heuristic(env, s) for LunarLanderContinuous: writes 2 actions in [-1, 1] (stateless)
void lunar_lander_heuristic(const double* obs, float* action, const LunarLanderGains& gains = {});
void lunar_lander_heuristic(const float* obs, float* action, const LunarLanderGains& gains = {});

/// LunarLanderContinuous-v2: gym's PD controller; set_gains() may be called before any act()
class LunarLanderHeuristic final : public HeuristicController {
 public:
  explicit LunarLanderHeuristic(LunarLanderGains gains = {});
  const std::string& env_id() const override;
  void reset() override {}
  void act(const float* obs, float* action) override;
  /// replace the gains (throws std::invalid_argument for a non-finite gain)
  void set_gains(const LunarLanderGains& gains);
  const LunarLanderGains& gains() const { return gains_; }

 private:
  LunarLanderGains gains_;
};

/// BipedalWalker-v2: the walking state machine of gym's bipedal_walker.py __main__
/// (STAY_ON_ONE_LEG -> PUT_OTHER_DOWN -> PUSH_OFF, then the legs swap roles).
/// Faithful to gym's loop `reset(); a = 0; loop { s = step(a); a = f(s) }`: the first act() after
/// reset() ignores the reset observation and returns zeros.
class BipedalWalkerHeuristic final : public HeuristicController {
 public:
  enum class Phase { kStayOnOneLeg = 1, kPutOtherDown = 2, kPushOff = 3 };
  static constexpr double kSpeed = 0.29;  // falls forward on higher speed
  static constexpr double kSupportKneeAngle = 0.1;

  BipedalWalkerHeuristic() { reset(); }
  const std::string& env_id() const override;
  void reset() override;
  void act(const float* obs, float* action) override;

  Phase phase() const { return phase_; }
  int moving_leg() const { return moving_leg_; }

 private:
  bool started_ = false;
  Phase phase_ = Phase::kStayOnOneLeg;
  int moving_leg_ = 0;
  int supporting_leg_ = 1;
  double supporting_knee_angle_ = kSupportKneeAngle;
};

/// the heuristic for a gym id; throws std::invalid_argument naming the ids that have one
std::unique_ptr<HeuristicController> make_heuristic(const std::string& env_id);
/// true if make_heuristic(env_id) succeeds
bool has_heuristic(const std::string& env_id);

}  // namespace vild::envs
