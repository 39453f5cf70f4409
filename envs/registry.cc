#include "envs/registry.h"

#include <map>
#include <mutex>
#include <stdexcept>

namespace vild::envs {

namespace {

struct Registry {
  std::vector<std::string> order;
  std::map<std::string, EnvFactory> factories;
  std::map<std::string, EnvSpec> specs;
  std::mutex mutex;
};

Registry& raw_registry() {
  static Registry registry;
  return registry;
}

Registry& registry() {
  static std::once_flag once;
  std::call_once(once, [] {
    register_classic_envs();
    register_mujoco_envs();
    register_box2d_envs();
  });
  return raw_registry();
}

}  // namespace

void register_env(const std::string& id, EnvFactory factory) {
  auto& r = raw_registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  if (r.factories.count(id)) throw std::invalid_argument("register_env: id '" + id + "' is taken");
  r.order.push_back(id);
  r.factories.emplace(id, std::move(factory));
}

std::vector<std::string> registered_env_ids() {
  auto& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  return r.order;
}

bool is_registered(const std::string& id) {
  auto& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  return r.factories.count(id) > 0;
}

std::unique_ptr<Env> make_env(const std::string& id, const EnvOptions& opts) {
  auto& r = registry();
  EnvFactory factory;
  {
    std::lock_guard<std::mutex> lock(r.mutex);
    auto it = r.factories.find(id);
    if (it == r.factories.end()) {
      std::string known;
      for (const auto& k : r.order) known += (known.empty() ? "" : ", ") + k;
      throw std::invalid_argument("unknown env id '" + id + "'; registered ids: " + known +
                                  " (see `vild envs`)");
    }
    factory = it->second;
  }
  return factory(opts);
}

const EnvSpec& env_spec(const std::string& id) {
  auto& r = registry();
  {
    std::lock_guard<std::mutex> lock(r.mutex);
    auto it = r.specs.find(id);
    if (it != r.specs.end()) return it->second;
  }
  auto env = make_env(id);
  std::lock_guard<std::mutex> lock(r.mutex);
  return r.specs.emplace(id, env->spec()).first->second;
}

}  // namespace vild::envs
