// envs/box2d/lunar_lander.h: LunarLanderContinuous-v2 (gym 0.10.5 on Box2D 2.4.1; env_spec.md
// section 10).
//
// Deviations from gym 0.10.5, all deliberate:
//  * the action is clipped to [-1, 1] (0.10.5 asserts instead; the reference wraps the env in
//    ClipGymWrapper, so every recorded action was already clipped); a NaN action throws;
//  * the decorative engine particles are not simulated (they never touch the lander);
//  * a fresh b2World per episode.
#pragma once

#include <array>
#include <memory>
#include <optional>

#include "envs/env.h"

class b2World;
class b2Body;

namespace vild::envs {

class LunarLander final : public Env {
 public:
  static constexpr double kScale = 30.0;
  static constexpr double kMainEnginePower = 13.0, kSideEnginePower = 0.6;
  static constexpr double kInitialRandom = 1000.0;
  static constexpr double kViewportW = 600.0, kViewportH = 400.0;
  static constexpr int kChunks = 11;

  LunarLander();
  ~LunarLander() override;

  // introspection (tests, diagnostics); valid after reset()
  /// a lander-ground contact happened this episode (the crash flag)
  bool game_over() const { return game_over_; }
  /// Box2D's awake flag of the lander body (asleep = landed at rest)
  bool lander_awake() const;
  /// lander body origin (m)
  std::array<double, 2> lander_position() const;
  /// ground contact flags of legs[0] (+x side) and legs[1]
  std::array<bool, 2> leg_contact() const { return {leg_contact_[0], leg_contact_[1]}; }
  /// helipad height H/4 (the smoothed terrain surface there is 0.99 of it)
  double helipad_y() const { return helipad_y_; }

 protected:
  void reset_impl(NumpyRandom& rng, double* obs) override;
  StepResult step_impl(const float* action, double* obs) override;

 private:
  class ContactListener;
  StepResult advance(NumpyRandom& rng, double a0, double a1, double* obs);

  std::unique_ptr<ContactListener> listener_;  // declared before world_: outlives it
  std::unique_ptr<b2World> world_;
  b2Body* lander_ = nullptr;
  std::array<b2Body*, 2> legs_{};
  std::array<bool, 2> leg_contact_{};
  bool game_over_ = false;
  std::optional<double> prev_shaping_;
  double helipad_y_ = 0.0;
};

std::unique_ptr<Env> make_lunar_lander_continuous(const EnvOptions& opts);

}  // namespace vild::envs
