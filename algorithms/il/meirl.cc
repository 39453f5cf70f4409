#include "algorithms/il/meirl.h"

#include <CLI/CLI.hpp>

#include <torch/torch.h>

#include "algorithms/rl/rl_util.h"
#include "vild/error.h"
#include "vild/json_io.h"

namespace vild::algo {

at::Tensor meirl_loss(const at::Tensor& x_real, const at::Tensor& x_fake) {
  return -(x_real.mean() - x_fake.mean());
}

MeIrl::MeIrl(DemoTensors demos, const MeIrlConfig& config, const IlCommonConfig& common,
             const std::string& algo, const std::string& env_id)
    : RewardNetLearner("meirl", std::move(demos), common, algo, env_id), config_(config) {
  VILD_CHECK(config.reward_clip > 0, "ME-IRL: --meirl.reward-clip must be > 0 (the reward is "
             "clip sigmoid(f)), got ", config.reward_clip);
  init_reward_net(config.reward_clip, RewardOutput::kLinear);
}

MeIrl::~MeIrl() = default;


Metrics MeIrl::step(const at::Tensor& s_real, const at::Tensor& a_real,
                    const TransitionBatch& agent, RlTrainer& trainer, int64_t /*total_step*/) {
  const at::Tensor x_real_in = at::cat({s_real, a_real}, 1);
  const at::Tensor x_fake_in = at::cat({agent_states(agent), agent.act}, 1);
  at::Tensor x_real, x_fake;
  const PenalisedStep s = penalised_update(
      *optim_,
      [&] {
        x_real = net_->forward(x_real_in);
        x_fake = net_->forward(x_fake_in);
        return meirl_loss(x_real, x_fake);
      },
      [this](const at::Tensor& x) { return net_->forward(x); }, x_real_in, x_fake_in, trainer);
  const at::Tensor &loss = s.loss, &gp = s.penalty;
  return {{"meirl/loss", loss.item<double>()},
          {"meirl/gp", gp.item<double>()},
          {"meirl/reward_real", x_real.mean().item<double>()},
          {"meirl/reward_fake", x_fake.mean().item<double>()}};
}

std::string MeIrl::summary_json() const {
  Json o = Json::object(), m = Json::object();
  m["reward_clip"] = config_.reward_clip;
  m["gp_lambda"] = common_.gp_lambda;
  o["meirl"] = m;
  return dump_json(o);
}



void add_options(CLI::App& app, MeIrlConfig& c) {
  app.add_option("--meirl.reward-clip", c.reward_clip, "ME-IRL reward bound: x = clip sigmoid(f)")
      ->capture_default_str();
}

}  // namespace vild::algo
