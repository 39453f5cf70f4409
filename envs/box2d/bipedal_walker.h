// envs/box2d/bipedal_walker.h: BipedalWalker-v2, normal (non-hardcore) terrain (gym 0.10.5 on
// Box2D 2.4.1; env_spec.md section 11).
//
// Notes:
//  * the action is clipped to [-1, 1] (gym only uses sign(a) and clip(|a|, 0, 1), so this changes
//    nothing for finite actions); a NaN action throws;
//  * motors are set with Box2D 2.3.2 wake semantics (see box2d_common.h, RevoluteMotor);
//  * the lidar keeps gym v2's first-reported-hit callback (v3 keeps the closest hit);
//  * the clouds are not built, but their 110 uniform draws are consumed;
//  * a fresh b2World per episode.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <vector>

#include "envs/env.h"

class b2World;
class b2Body;
class b2RevoluteJoint;

namespace vild::envs {

class BipedalWalker final : public Env {
 public:
  static constexpr double kScale = 30.0;
  static constexpr double kMotorsTorque = 80.0, kSpeedHip = 4.0, kSpeedKnee = 6.0;
  static constexpr double kLidarRange = 160.0 / kScale;
  static constexpr double kInitialRandom = 5.0;
  static constexpr double kViewportW = 600.0, kViewportH = 400.0;
  static constexpr double kTerrainStep = 14.0 / kScale;
  static constexpr int kTerrainLength = 200;
  static constexpr double kTerrainHeight = kViewportH / kScale / 4;
  static constexpr int kTerrainGrass = 10;
  static constexpr int kTerrainStartpad = 20;
  static constexpr double kFriction = 2.5;
  static constexpr int kLidarCount = 10;

  BipedalWalker();
  ~BipedalWalker() override;

  // introspection (tests, diagnostics); valid after reset()
  /// a hull-ground contact happened this episode
  bool game_over() const { return game_over_; }
  /// hull body origin (m)
  std::array<double, 2> hull_position() const;
  /// the terrain polyline of this episode (kTerrainLength points)
  const std::vector<double>& terrain_x() const { return terrain_x_; }
  const std::vector<double>& terrain_y() const { return terrain_y_; }

 protected:
  void reset_impl(NumpyRandom& rng, double* obs) override;
  StepResult step_impl(const float* action, double* obs) override;

 private:
  class ContactListener;
  void generate_terrain(NumpyRandom& rng);
  StepResult advance(const double* action, double* obs);

  std::unique_ptr<ContactListener> listener_;  // declared before world_: outlives it
  std::unique_ptr<b2World> world_;
  b2Body* hull_ = nullptr;
  std::array<b2Body*, 4> legs_{};             // upper(-1), lower(-1), upper(+1), lower(+1)
  std::array<b2RevoluteJoint*, 4> joints_{};  // hip(-1), knee(-1), hip(+1), knee(+1)
  std::array<bool, 4> leg_contact_{};         // only the lower legs (1 and 3) are tracked
  bool game_over_ = false;
  std::optional<double> prev_shaping_;
  std::vector<double> terrain_x_, terrain_y_;
};

std::unique_ptr<Env> make_bipedal_walker(const EnvOptions& opts);

}  // namespace vild::envs
