// Reacher-v2 (env_spec.md section 6)
#include <cmath>
#include <stdexcept>

#include "envs/mujoco/mujoco_envs.h"

namespace vild::envs {

namespace {

class Reacher final : public MujocoEnv {
 public:
  static constexpr int kNq = 4, kNv = 4, kNu = 2;

  Reacher()
      : MujocoEnv(make_mujoco_spec("Reacher-v2", 11, kNu, 1.f, 50, 0.02, 2, -3.75), "reacher", 2) {
    fingertip_ = mj_name2id(model(), mjOBJ_BODY, "fingertip");
    target_ = mj_name2id(model(), mjOBJ_BODY, "target");
    if (fingertip_ < 0 || target_ < 0)
      throw std::runtime_error("Reacher-v2: reacher.xml lacks body 'fingertip' or 'target'");
  }

 protected:
  void reset_impl(NumpyRandom& rng, double* obs) override {
    reset_data();
    const mjModel* m = model();
    double qpos[kNq], qvel[kNv];
    for (int i = 0; i < kNq; ++i) qpos[i] = m->qpos0[i] + rng.uniform(-0.1, 0.1);
    // gym 0.10.5 redraws while |goal| >= 2, which never happens: a square goal, 2 draws
    double gx = 0.0, gy = 0.0;
    do {
      gx = rng.uniform(-0.2, 0.2);
      gy = rng.uniform(-0.2, 0.2);
    } while (std::sqrt(gx * gx + gy * gy) >= 2.0);
    qpos[2] = gx;
    qpos[3] = gy;
    for (int i = 0; i < kNv; ++i) qvel[i] = rng.uniform(-0.005, 0.005);
    qvel[2] = qvel[3] = 0.0;
    set_state(qpos, qvel);
    observe(obs);
  }

  StepResult step_impl(const float* action, double* obs) override {
    // the reward is computed before simulating, from the stale fingertip/target positions
    const double* tip = body_xpos(fingertip_);
    const double* target = body_xpos(target_);
    double dist2 = 0.0;
    for (int k = 0; k < 3; ++k) dist2 += (tip[k] - target[k]) * (tip[k] - target[k]);
    const double ctrl = squared_norm(action, kNu);
    StepResult r;
    r.reward = -std::sqrt(dist2) - ctrl;
    r.unstable = !do_simulation(action);
    observe(obs);
    return r;
  }

 private:
  void observe(double* obs) const {
    const mjData* d = data();
    obs[0] = std::cos(d->qpos[0]);
    obs[1] = std::cos(d->qpos[1]);
    obs[2] = std::sin(d->qpos[0]);
    obs[3] = std::sin(d->qpos[1]);
    obs[4] = d->qpos[2];
    obs[5] = d->qpos[3];
    obs[6] = d->qvel[0];
    obs[7] = d->qvel[1];
    const double* tip = body_xpos(fingertip_);
    const double* target = body_xpos(target_);
    for (int k = 0; k < 3; ++k) obs[8 + k] = tip[k] - target[k];
  }

  int fingertip_ = -1, target_ = -1;
};

}  // namespace

std::unique_ptr<Env> make_reacher(const EnvOptions&) { return std::make_unique<Reacher>(); }

}  // namespace vild::envs
