#include "algorithms/il/gail.h"

#include <CLI/CLI.hpp>

#include <torch/torch.h>

#include "algorithms/rl/rl_util.h"
#include "vild/error.h"
#include "vild/json_io.h"

namespace vild::algo {

at::Tensor gail_loss(const at::Tensor& f_real, const at::Tensor& f_fake, bool bce_negative) {
  const double real_label = bce_negative ? 0.0 : 1.0;
  return bce_logits(f_real, real_label) + bce_logits(f_fake, 1.0 - real_label);
}

Gail::Gail(DemoTensors demos, const GailConfig& config, const IlCommonConfig& common,
           const std::string& algo, const std::string& env_id)
    : RewardNetLearner("gail", std::move(demos), common, algo, env_id),
      config_(config) {
  VILD_CHECK(config.reward_clip >= 0, "GAIL: --gail.reward-clip must be >= 0, got ",
             config.reward_clip);
  init_reward_net(config.reward_clip, bce_reward_output(common_.bce_negative));
}

Gail::~Gail() = default;


Metrics Gail::step(const at::Tensor& s_real, const at::Tensor& a_real, const TransitionBatch& agent,
                   RlTrainer& trainer, int64_t /*total_step*/) {
  const at::Tensor x_real_in = at::cat({s_real, a_real}, 1);
  const at::Tensor x_fake_in = at::cat({agent_states(agent), agent.act}, 1);
  at::Tensor f_real, f_fake;
  const PenalisedStep s = penalised_update(
      *optim_,
      [&] {  // the BCE acts on the network's output (the logit itself with the default clip 0)
        f_real = net_->forward(x_real_in);
        f_fake = net_->forward(x_fake_in);
        return gail_loss(f_real, f_fake, common_.bce_negative);
      },
      [this](const at::Tensor& x) { return net_->forward(x); }, x_real_in, x_fake_in, trainer);
  const at::Tensor &loss = s.loss, &gp = s.penalty;
  c10::NoGradGuard no_grad;
  return {{"gail/loss", loss.item<double>()},
          {"gail/gp", gp.item<double>()},
          {"gail/reward_real", reward_from_output(f_real.detach(), output_).mean().item<double>()},
          {"gail/reward_fake", reward_from_output(f_fake.detach(), output_).mean().item<double>()},
          {"gail/d_real", at::sigmoid(f_real.detach()).mean().item<double>()},
          {"gail/d_fake", at::sigmoid(f_fake.detach()).mean().item<double>()}};
}

std::string Gail::summary_json() const {
  Json o = Json::object(), m = Json::object();
  m["reward"] = output_ == RewardOutput::kSoftplus ? "softplus" : "logsigmoid-negative";
  m["bce_negative"] = common_.bce_negative;
  m["gp_lambda"] = common_.gp_lambda;
  o["gail"] = m;
  return dump_json(o);
}



void add_options(CLI::App& app, GailConfig& c) {
  app.add_option("--gail.reward-clip", c.reward_clip,
                 "GAIL discriminator output clip (0: raw logits, the reference's)")
      ->capture_default_str();
}

}  // namespace vild::algo
