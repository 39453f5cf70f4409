// tools/deploy_example.cc (build/vild_deploy): runs a policy exported by `vild export` with
// nothing but LibTorch and the vild envs.
//
//   vild_deploy --policy policy.pt [--episodes N] [--seed S] [--json]
//
// Episode i runs on a fresh env seeded with seed + i (as `vild eval`), with the module's
// forward(obs) (the deterministic action in env units) at every step; prints the returns.
#include <ATen/Parallel.h>
#include <torch/script.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "envs/registry.h"

namespace {

int usage(const char* msg) {
  std::fprintf(stderr,
               "vild_deploy: error: %s\nusage: vild_deploy --policy policy.pt [--episodes N] "
               "[--seed S] [--json]\n",
               msg);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string policy_path;
  long long episodes = 10;
  unsigned long long seed = 0;
  bool json = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    try {
      if (a == "--policy" && has_value) {
        policy_path = argv[++i];
      } else if (a == "--episodes" && has_value) {
        episodes = std::stoll(argv[++i]);
      } else if (a == "--seed" && has_value) {
        seed = std::stoull(argv[++i]);
      } else if (a == "--json") {
        json = true;
      } else if (a == "--help" || a == "-h") {
        std::printf("usage: vild_deploy --policy policy.pt [--episodes N] [--seed S] [--json]\n");
        return 0;
      } else {
        return usage(("unknown or incomplete argument '" + a + "'").c_str());
      }
    } catch (const std::exception&) {
      return usage(("bad value for '" + a + "'").c_str());
    }
  }
  if (policy_path.empty()) return usage("--policy is required");
  if (episodes < 1) return usage("--episodes must be >= 1");
  try {
    at::set_num_threads(1);
    torch::jit::Module policy = torch::jit::load(policy_path);
    const std::string env_id = policy.attr("env_id").toStringRef();
    auto env = vild::envs::make_env(env_id);
    const vild::envs::EnvSpec spec = env->spec();  // a copy: env is remade per episode
    if (policy.attr("obs_dim").toInt() != spec.obs_dim || policy.attr("act_dim").toInt() != spec.act_dim)
      throw std::runtime_error("the policy's obs_dim/act_dim do not match env " + env_id);
    c10::InferenceMode guard;
    std::vector<float> obs(static_cast<size_t>(spec.obs_dim));
    std::vector<double> returns;
    for (long long ep = 0; ep < episodes; ++ep) {
      if (ep > 0) env = vild::envs::make_env(env_id);  // a fresh env per episode, as `vild eval`
      env->seed(seed + static_cast<unsigned long long>(ep));
      env->reset(obs.data());
      double ret = 0;
      for (;;) {
        at::Tensor o = at::from_blob(obs.data(), {1, spec.obs_dim}, at::kFloat);
        at::Tensor a = policy.forward({o}).toTensor().contiguous();
        const vild::envs::StepResult r = env->step(a.data_ptr<float>(), obs.data());
        ret += r.reward;
        if (r.terminated || r.truncated) break;
      }
      returns.push_back(ret);
    }
    double mean = 0;
    for (double r : returns) mean += r;
    mean /= static_cast<double>(returns.size());
    if (json) {
      std::printf("{\"env\":\"%s\",\"episodes\":%lld,\"seed\":%llu,\"mean_return\":%.17g,"
                  "\"returns\":[", env_id.c_str(), episodes, seed, mean);
      for (size_t i = 0; i < returns.size(); ++i) std::printf("%s%.17g", i ? "," : "", returns[i]);
      std::printf("]}\n");
    } else {
      for (size_t i = 0; i < returns.size(); ++i)
        std::printf("episode %zu (seed %llu): return %.3f\n", i, seed + i, returns[i]);
      std::printf("%s | %lld episodes | mean return %.3f\n", env_id.c_str(), episodes, mean);
    }
  } catch (const std::exception& e) {
    std::string msg = e.what();
    const auto cut = msg.find("\nException raised from");
    if (cut != std::string::npos) msg = msg.substr(0, cut);
    std::fprintf(stderr, "vild_deploy: error: %s\n", msg.c_str());
    return 1;
  }
  return 0;
}
