#include "envs/env.h"

#include <algorithm>

namespace vild::envs {

void Env::reset(float* obs, std::optional<uint64_t> seed) {
  if (seed) this->seed(*seed);
  obs_.assign(static_cast<size_t>(spec_.obs_dim), 0.0);
  reset_impl(rng_, obs_.data());
  elapsed_ = 0;
  std::transform(obs_.begin(), obs_.end(), obs, [](double v) { return static_cast<float>(v); });
}

StepResult Env::step(const float* action, float* obs) {
  if (obs_.empty()) obs_.assign(static_cast<size_t>(spec_.obs_dim), 0.0);
  StepResult r = step_impl(action, obs_.data());
  ++elapsed_;
  if (r.unstable) {
    ++unstable_count_;
    r.terminated = false;
    r.truncated = true;
  } else if (!r.terminated && elapsed_ >= spec_.max_episode_steps) {
    r.truncated = true;
  }
  std::transform(obs_.begin(), obs_.end(), obs, [](double v) { return static_cast<float>(v); });
  return r;
}

std::string EnvOptions::get(const std::string& key, const std::string& fallback) const {
  for (const auto& [k, v] : flags)
    if (k == key) return v;
  return fallback;
}

}  // namespace vild::envs
