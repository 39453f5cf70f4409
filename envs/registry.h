// envs/registry.h: environments by gym id.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "envs/env.h"

namespace vild::envs {

using EnvFactory = std::function<std::unique_ptr<Env>(const EnvOptions&)>;

/// register a factory under a gym id (throws if the id is taken)
void register_env(const std::string& id, EnvFactory factory);
/// make an env by gym id; throws std::invalid_argument naming the known ids for an unknown one
std::unique_ptr<Env> make_env(const std::string& id, const EnvOptions& opts = {});
/// the spec of a registered env (makes one instance the first time, then caches it)
const EnvSpec& env_spec(const std::string& id);
/// every registered gym id, in registration order
std::vector<std::string> registered_env_ids();
/// true if the id is registered
bool is_registered(const std::string& id);

// registration hooks of each env family (called once, in this order, by the registry)
void register_classic_envs();
void register_mujoco_envs();
void register_box2d_envs();

}  // namespace vild::envs
