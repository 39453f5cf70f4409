// envs/classic/pendulum.h: Pendulum-v0 (gym 0.10.5 classic control; env_spec.md section 9).
#pragma once

#include <memory>

#include "envs/env.h"

namespace vild::envs {

class Pendulum final : public Env {
 public:
  static constexpr double kMaxSpeed = 8.0, kMaxTorque = 2.0, kDt = 0.05, kG = 10.0, kM = 1.0,
                          kL = 1.0;
  Pendulum();

  /// the physical state (theta, theta_dot); theta = 0 points up
  double theta() const { return theta_; }
  double theta_dot() const { return theta_dot_; }
  /// set the state directly (for tests and demonstration replay)
  void set_state(double theta, double theta_dot, float* obs);

 protected:
  void reset_impl(NumpyRandom& rng, double* obs) override;
  StepResult step_impl(const float* action, double* obs) override;

 private:
  void observe(double* obs) const;
  double theta_ = 0.0, theta_dot_ = 0.0;
};

std::unique_ptr<Env> make_pendulum(const EnvOptions& opts);

}  // namespace vild::envs
