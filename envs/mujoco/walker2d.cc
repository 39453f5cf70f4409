// Walker2d-v2 (env_spec.md section 3)
#include <algorithm>
#include <cmath>

#include "envs/mujoco/mujoco_envs.h"

namespace vild::envs {

namespace {

class Walker2d final : public MujocoEnv {
 public:
  static constexpr int kNq = 9, kNv = 9, kNu = 6;

  Walker2d()
      : MujocoEnv(make_mujoco_spec("Walker2d-v2", 17, kNu, 1.f, 1000, 0.008, 4, kNoRewardThreshold),
                  "walker2d", 4) {}

 protected:
  void reset_impl(NumpyRandom& rng, double* obs) override {
    reset_perturbed(rng, 0.005, VelocityNoise::kUniform, 0.005);
    observe(obs);
  }

  StepResult step_impl(const float* action, double* obs) override {
    const mjData* d = data();
    const double x_before = d->qpos[0];
    StepResult r;
    r.unstable = !do_simulation(action);
    const double ctrl_cost = squared_norm(action, kNu);
    const double dt = model()->opt.timestep * frame_skip();
    r.reward = (d->qpos[0] - x_before) / dt + 1.0 - 1e-3 * ctrl_cost;
    // alive while 0.8 < height < 2 and -1 < pitch < 1 (no finiteness test in gym)
    const double height = d->qpos[1], pitch = d->qpos[2];
    r.terminated = !(height > 0.8 && height < 2.0 && pitch > -1.0 && pitch < 1.0);
    observe(obs);
    return r;
  }

 private:
  void observe(double* obs) const {
    const mjData* d = data();
    for (int i = 0; i < kNq - 1; ++i) obs[i] = d->qpos[i + 1];
    for (int i = 0; i < kNv; ++i) obs[kNq - 1 + i] = std::clamp(d->qvel[i], -10.0, 10.0);
  }
};

}  // namespace

std::unique_ptr<Env> make_walker2d(const EnvOptions&) { return std::make_unique<Walker2d>(); }

}  // namespace vild::envs
