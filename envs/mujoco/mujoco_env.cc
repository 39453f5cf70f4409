#include "envs/mujoco/mujoco_env.h"

#include <cmath>
#include <cstring>
#include <map>
#include <mutex>
#include <stdexcept>

#include "envs/mujoco/assets.h"

namespace vild::envs {

namespace {

void throw_mujoco_error(const char* msg) { throw std::runtime_error(std::string("MuJoCo error: ") + msg); }
// warnings (e.g. unstable simulation) are counted in mjData and handled by the env; keep quiet
void ignore_mujoco_warning(const char*) {}

struct ModelDeleter {
  void operator()(const mjModel* m) const { mj_deleteModel(const_cast<mjModel*>(m)); }
};

}  // namespace

void init_mujoco() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = throw_mujoco_error;
    mju_user_warning = ignore_mujoco_warning;
  });
}

std::shared_ptr<const mjModel> load_model(const std::string& name) {
  init_mujoco();
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const mjModel>> cache;
  std::lock_guard<std::mutex> lock(mutex);
  auto it = cache.find(name);
  if (it != cache.end()) return it->second;

  const auto& files = embedded_mjcf();
  auto file = files.find(name);
  if (file == files.end())
    throw std::invalid_argument("load_model: no embedded model '" + name +
                                "' (add envs/assets/" + name + ".xml to VILD_ASSET_FILES)");
  // load from a virtual file system holding the embedded text
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const std::string fname = name + ".xml";
  const std::string& xml = file->second;
  if (mj_makeEmptyFileVFS(vfs.get(), fname.c_str(), static_cast<int>(xml.size())) != 0)
    throw std::runtime_error("load_model: cannot create VFS file for " + fname);
  const int idx = mj_findFileVFS(vfs.get(), fname.c_str());
  std::memcpy(vfs->filedata[idx], xml.data(), xml.size());
  char error[1024] = {0};
  mjModel* m = mj_loadXML(fname.c_str(), vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (!m) throw std::runtime_error("load_model: MuJoCo could not load " + fname + ": " + error);
  std::shared_ptr<const mjModel> model(m, ModelDeleter{});
  cache.emplace(name, model);
  return model;
}

CfrcVariant parse_cfrc_variant(const EnvOptions& opts, CfrcVariant fallback) {
  const std::string v = opts.get("cfrc", "");
  if (v.empty()) return fallback;
  if (v == "A" || v == "a") return CfrcVariant::kA;
  if (v == "B" || v == "b") return CfrcVariant::kB;
  throw std::invalid_argument("env option cfrc must be A or B, got '" + v + "'");
}

MujocoEnv::MujocoEnv(EnvSpec spec, const std::string& model_name, int frame_skip, CfrcVariant cfrc)
    : Env(std::move(spec)), model_(load_model(model_name)), frame_skip_(frame_skip), cfrc_(cfrc) {
  data_ = mj_makeData(model_.get());
  if (!data_) throw std::runtime_error("MujocoEnv: mj_makeData failed for " + model_name);
}

MujocoEnv::~MujocoEnv() {
  if (data_) mj_deleteData(data_);
}

void MujocoEnv::reset_data() { mj_resetData(model_.get(), data_); }

void MujocoEnv::set_state(const double* qpos, const double* qvel) {
  const mjModel* m = model_.get();
  std::memcpy(data_->qpos, qpos, sizeof(mjtNum) * static_cast<size_t>(m->nq));
  std::memcpy(data_->qvel, qvel, sizeof(mjtNum) * static_cast<size_t>(m->nv));
  mj_forward(m, data_);
  if (cfrc_ != CfrcVariant::kNone) mj_rnePostConstraint(m, data_);
}

bool MujocoEnv::do_simulation(const float* action) {
  const mjModel* m = model_.get();
  for (int i = 0; i < m->nu; ++i) data_->ctrl[i] = static_cast<mjtNum>(action[i]);
  const int before = data_->warning[mjWARN_BADQACC].number;
  if (cfrc_ == CfrcVariant::kB) {
    for (int k = 0; k < frame_skip_ - 1; ++k) mj_step(m, data_);
    // last substep as mj_step does it for RK4, with rnePostConstraint after the forward pass
    mj_checkPos(m, data_);
    mj_checkVel(m, data_);
    mj_forward(m, data_);
    mj_rnePostConstraint(m, data_);
    mj_checkAcc(m, data_);
    if (m->opt.integrator == mjINT_RK4)
      mj_RungeKutta(m, data_, 4);
    else
      mj_Euler(m, data_);
  } else {
    for (int k = 0; k < frame_skip_; ++k) mj_step(m, data_);
    if (cfrc_ == CfrcVariant::kA) mj_rnePostConstraint(m, data_);
  }
  // unstable: MuJoCo reset the state after a bad acceleration, or the state is not finite
  if (data_->warning[mjWARN_BADQACC].number != before) return false;
  for (int i = 0; i < m->nq; ++i)
    if (!std::isfinite(data_->qpos[i])) return false;
  for (int i = 0; i < m->nv; ++i)
    if (!std::isfinite(data_->qvel[i])) return false;
  return true;
}

}  // namespace vild::envs
