// envs/box2d/box2d_common.h: helpers shared by the Box2D envs (internal to envs/box2d).
#pragma once

#include <box2d/box2d.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace vild::envs::box2d {

/// gym's world.Step(1.0/FPS, 6*30, 2*30) for both envs
constexpr double kFps = 50.0;
constexpr int kVelocityIterations = 6 * 30;
constexpr int kPositionIterations = 2 * 30;

/// Python float -> Box2D float32 vector
inline b2Vec2 vec(double x, double y) {
  return b2Vec2(static_cast<float>(x), static_cast<float>(y));
}

/// numpy's sign (sign(0) = 0)
inline double sign(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }

/// the action clipped to [-1, 1] (gym 0.10.5 asserts for LunarLander; the reference clips with its
/// ClipGymWrapper). NaN cannot be clipped meaningfully, so it is an error.
inline double clip_action(const std::string& env_id, const float* action, int i) {
  const double a = static_cast<double>(action[i]);
  if (std::isnan(a))
    throw std::invalid_argument(env_id + ": action[" + std::to_string(i) +
                                "] is NaN, expected a number in [-1, 1] (check the policy output)");
  return std::clamp(a, -1.0, 1.0);
}

/// Sets a revolute joint's motor speed and torque with Box2D 2.3.2 semantics (env_spec 11.5).
/// 2.3.2's setters always call SetAwake(true) on both bodies, which only wakes sleeping bodies (an
/// awake body keeps its sleep timer). 2.4.1's setters wake only when the value changes, and 2.4.1's
/// SetAwake(true) also clears the sleep timer of an awake body. So: wake sleeping bodies only, then
/// write the two fields directly (reached through the protected-member pointer idiom, no UB).
class RevoluteMotor : private b2RevoluteJoint {
 public:
  static void set(b2RevoluteJoint* joint, float speed, float max_torque) {
    for (b2Body* b : {joint->GetBodyA(), joint->GetBodyB()})
      if (!b->IsAwake()) b->SetAwake(true);
    joint->*speed_member() = speed;
    joint->*torque_member() = max_torque;
  }

 private:
  static float b2RevoluteJoint::*speed_member() { return &RevoluteMotor::m_motorSpeed; }
  static float b2RevoluteJoint::*torque_member() { return &RevoluteMotor::m_maxMotorTorque; }
};

}  // namespace vild::envs::box2d
