#include "envs/box2d/heuristics.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

namespace vild::envs {

namespace {

const std::string kLunarId = "LunarLanderContinuous-v2";
const std::string kBipedalId = "BipedalWalker-v2";

template <typename T>
void lunar_lander_heuristic_impl(const T* obs, float* action, const LunarLanderGains& g) {
  double s[8];
  for (int i = 0; i < 8; ++i) s[i] = static_cast<double>(obs[i]);
  // the angle should point towards the centre (s0 position, s2 horizontal speed), at most 0.4 rad
  const double angle_targ = std::clamp(s[0] * 0.5 + s[2] * 1.0, -0.4, 0.4);
  // the target height is proportional to the horizontal offset
  const double hover_targ = 0.55 * std::abs(s[0]);
  double angle_todo = (angle_targ - s[4]) * g.angle_kp - s[5] * g.angle_kd;
  double hover_todo = (hover_targ - s[1]) * g.hover_kp - s[3] * g.hover_kd;
  // after leg contact only the fall speed is reduced
  if (s[6] != 0.0 || s[7] != 0.0) {
    angle_todo = 0.0;
    hover_todo = -s[3] * 0.5;
  }
  action[0] = static_cast<float>(std::clamp(hover_todo * 20 - 1, -1.0, 1.0));
  action[1] = static_cast<float>(std::clamp(-angle_todo * 20, -1.0, 1.0));
}

}  // namespace

void lunar_lander_heuristic(const double* obs, float* action, const LunarLanderGains& gains) {
  lunar_lander_heuristic_impl(obs, action, gains);
}

void lunar_lander_heuristic(const float* obs, float* action, const LunarLanderGains& gains) {
  lunar_lander_heuristic_impl(obs, action, gains);
}

LunarLanderHeuristic::LunarLanderHeuristic(LunarLanderGains gains) { set_gains(gains); }

const std::string& LunarLanderHeuristic::env_id() const { return kLunarId; }

void LunarLanderHeuristic::set_gains(const LunarLanderGains& gains) {
  const std::pair<const char*, double> named[] = {{"angle_kp", gains.angle_kp},
                                                  {"angle_kd", gains.angle_kd},
                                                  {"hover_kp", gains.hover_kp},
                                                  {"hover_kd", gains.hover_kd}};
  for (const auto& [name, value] : named)
    if (!std::isfinite(value))
      throw std::invalid_argument(std::string("LunarLanderHeuristic: gain ") + name + " is " +
                                  std::to_string(value) +
                                  ", expected a finite number (gym's defaults: angle 0.5/1.0, "
                                  "hover 0.5/0.5)");
  gains_ = gains;
}

void LunarLanderHeuristic::act(const float* obs, float* action) {
  lunar_lander_heuristic(obs, action, gains_);
}

const std::string& BipedalWalkerHeuristic::env_id() const { return kBipedalId; }

void BipedalWalkerHeuristic::reset() {
  started_ = false;
  phase_ = Phase::kStayOnOneLeg;
  moving_leg_ = 0;
  supporting_leg_ = 1 - moving_leg_;
  supporting_knee_angle_ = kSupportKneeAngle;
}

void BipedalWalkerHeuristic::act(const float* obs, float* action) {
  // gym steps a = [0, 0, 0, 0] first and only then reads observations
  if (!started_) {
    started_ = true;
    std::fill(action, action + 4, 0.f);
    return;
  }
  double s[24];
  for (int i = 0; i < 24; ++i) s[i] = static_cast<double>(obs[i]);

  const int moving_s_base = 4 + 5 * moving_leg_;
  const int supporting_s_base = 4 + 5 * supporting_leg_;
  // Python's None targets; `if targ:` also skips an exact 0.0, as gym does
  std::optional<double> hip_targ[2], knee_targ[2];
  double hip_todo[2] = {0.0, 0.0}, knee_todo[2] = {0.0, 0.0};

  if (phase_ == Phase::kStayOnOneLeg) {
    hip_targ[moving_leg_] = 1.1;
    knee_targ[moving_leg_] = -0.6;
    supporting_knee_angle_ += 0.03;
    if (s[2] > kSpeed) supporting_knee_angle_ += 0.03;
    supporting_knee_angle_ = std::min(supporting_knee_angle_, kSupportKneeAngle);
    knee_targ[supporting_leg_] = supporting_knee_angle_;
    if (s[supporting_s_base + 0] < 0.10) phase_ = Phase::kPutOtherDown;  // supporting leg is behind
  }
  if (phase_ == Phase::kPutOtherDown) {
    hip_targ[moving_leg_] = +0.1;
    knee_targ[moving_leg_] = kSupportKneeAngle;
    knee_targ[supporting_leg_] = supporting_knee_angle_;
    if (s[moving_s_base + 4] != 0.0) {
      phase_ = Phase::kPushOff;
      supporting_knee_angle_ = std::min(s[moving_s_base + 2], kSupportKneeAngle);
    }
  }
  if (phase_ == Phase::kPushOff) {
    knee_targ[moving_leg_] = supporting_knee_angle_;
    knee_targ[supporting_leg_] = +1.0;
    if (s[supporting_s_base + 2] > 0.88 || s[2] > 1.2 * kSpeed) {
      phase_ = Phase::kStayOnOneLeg;
      moving_leg_ = 1 - moving_leg_;
      supporting_leg_ = 1 - moving_leg_;
    }
  }

  auto set = [](const std::optional<double>& t) { return t.has_value() && *t != 0.0; };
  if (set(hip_targ[0])) hip_todo[0] = 0.9 * (*hip_targ[0] - s[4]) - 0.25 * s[5];
  if (set(hip_targ[1])) hip_todo[1] = 0.9 * (*hip_targ[1] - s[9]) - 0.25 * s[10];
  if (set(knee_targ[0])) knee_todo[0] = 4.0 * (*knee_targ[0] - s[6]) - 0.25 * s[7];
  if (set(knee_targ[1])) knee_todo[1] = 4.0 * (*knee_targ[1] - s[11]) - 0.25 * s[12];

  // PD to keep the head straight; damp oscillations with the vertical speed
  hip_todo[0] -= 0.9 * (0 - s[0]) - 1.5 * s[1];
  hip_todo[1] -= 0.9 * (0 - s[0]) - 1.5 * s[1];
  knee_todo[0] -= 15.0 * s[3];
  knee_todo[1] -= 15.0 * s[3];

  const double a[4] = {hip_todo[0], knee_todo[0], hip_todo[1], knee_todo[1]};
  for (int j = 0; j < 4; ++j) action[j] = static_cast<float>(std::clamp(0.5 * a[j], -1.0, 1.0));
}

std::unique_ptr<HeuristicController> make_heuristic(const std::string& env_id) {
  if (env_id == kLunarId) return std::make_unique<LunarLanderHeuristic>();
  if (env_id == kBipedalId) return std::make_unique<BipedalWalkerHeuristic>();
  throw std::invalid_argument("make_heuristic: no heuristic controller for env '" + env_id +
                              "' (available: " + kLunarId + ", " + kBipedalId + ")");
}

bool has_heuristic(const std::string& env_id) { return env_id == kLunarId || env_id == kBipedalId; }

}  // namespace vild::envs
