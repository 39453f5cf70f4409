// Swimmer-v2 (env_spec.md section 7)
#include "envs/mujoco/mujoco_envs.h"

namespace vild::envs {

namespace {

class Swimmer final : public MujocoEnv {
 public:
  static constexpr int kNq = 5, kNv = 5, kNu = 2;

  Swimmer()
      : MujocoEnv(make_mujoco_spec("Swimmer-v2", 8, kNu, 1.f, 1000, 0.04, 4, 360), "swimmer", 4) {}

 protected:
  void reset_impl(NumpyRandom& rng, double* obs) override {
    reset_data();
    const mjModel* m = model();
    double qpos[kNq], qvel[kNv];
    // qpos0 + U(-0.1, 0.1)^5, then qvel U(-0.1, 0.1)^5
    for (int i = 0; i < kNq; ++i) qpos[i] = m->qpos0[i] + rng.uniform(-0.1, 0.1);
    for (int i = 0; i < kNv; ++i) qvel[i] = rng.uniform(-0.1, 0.1);
    set_state(qpos, qvel);
    observe(obs);
  }

  StepResult step_impl(const float* action, double* obs) override {
    const mjData* d = data();
    const double x_before = d->qpos[0];
    StepResult r;
    r.unstable = !do_simulation(action);
    double ctrl = 0.0;
    for (int i = 0; i < kNu; ++i) ctrl += static_cast<double>(action[i]) * action[i];
    const double dt = model()->opt.timestep * frame_skip();
    r.reward = (d->qpos[0] - x_before) / dt - 1e-4 * ctrl;
    observe(obs);
    return r;
  }

 private:
  void observe(double* obs) const {
    const mjData* d = data();
    for (int i = 0; i < kNq - 2; ++i) obs[i] = d->qpos[i + 2];
    for (int i = 0; i < kNv; ++i) obs[kNq - 2 + i] = d->qvel[i];
  }
};

}  // namespace

std::unique_ptr<Env> make_swimmer(const EnvOptions&) { return std::make_unique<Swimmer>(); }

}  // namespace vild::envs
