#include "envs/classic/pendulum.h"

#include <algorithm>
#include <cmath>

#include "envs/registry.h"

namespace vild::envs {

namespace {

EnvSpec pendulum_spec() {
  EnvSpec s;
  s.id = "Pendulum-v0";
  s.obs_dim = 3;
  s.act_dim = 1;
  s.act_low = {-2.f};
  s.act_high = {2.f};
  s.max_episode_steps = 200;
  s.dt = Pendulum::kDt;
  s.frame_skip = 1;
  s.backend = "analytic";
  s.reward_threshold = std::nan("");
  return s;
}

// gym's angle_normalize with Python's floor-mod: ((x + pi) % (2 pi)) - pi
double angle_normalize(double x) {
  const double two_pi = 2.0 * M_PI;
  const double y = x + M_PI;
  return (y - two_pi * std::floor(y / two_pi)) - M_PI;
}

}  // namespace

Pendulum::Pendulum() : Env(pendulum_spec()) {}

void Pendulum::reset_impl(NumpyRandom& rng, double* obs) {
  // one 2-element uniform draw: low [-pi, -1], high [pi, 1]
  theta_ = rng.uniform(-M_PI, M_PI);
  theta_dot_ = rng.uniform(-1.0, 1.0);
  observe(obs);
}

StepResult Pendulum::step_impl(const float* action, double* obs) {
  // gym computes in float64 from the float32 action
  const double u = std::clamp(static_cast<double>(action[0]), -kMaxTorque, kMaxTorque);
  const double th = theta_, thdot = theta_dot_;
  const double n = angle_normalize(th);
  const double cost = n * n + 0.1 * thdot * thdot + 0.001 * u * u;
  // v0 order: velocity update, position update with the unclipped velocity, then clip
  double new_thdot = thdot + (-3.0 * kG / (2.0 * kL) * std::sin(th + M_PI) + 3.0 / (kM * kL * kL) * u) * kDt;
  const double new_th = th + new_thdot * kDt;
  new_thdot = std::clamp(new_thdot, -kMaxSpeed, kMaxSpeed);
  theta_ = new_th;
  theta_dot_ = new_thdot;
  observe(obs);
  StepResult r;
  r.reward = -cost;
  return r;
}

void Pendulum::observe(double* obs) const {
  obs[0] = std::cos(theta_);
  obs[1] = std::sin(theta_);
  obs[2] = theta_dot_;
}

void Pendulum::set_state(double theta, double theta_dot, float* obs) {
  theta_ = theta;
  theta_dot_ = theta_dot;
  double o[3];
  observe(o);
  for (int i = 0; i < 3; ++i) obs[i] = static_cast<float>(o[i]);
}

std::unique_ptr<Env> make_pendulum(const EnvOptions&) { return std::make_unique<Pendulum>(); }

void register_classic_envs() { register_env("Pendulum-v0", make_pendulum); }

}  // namespace vild::envs
