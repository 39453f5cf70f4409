#include "algorithms/il/airl.h"

#include <CLI/CLI.hpp>

#include <torch/torch.h>

#include "algorithms/rl/rl_util.h"
#include "algorithms/rl/sac.h"
#include "vild/error.h"
#include "vild/json_io.h"
#include "vild/rl_trainer.h"

namespace vild::algo {

at::Tensor airl_loss(const at::Tensor& x_real, const at::Tensor& x_fake, const at::Tensor& lp_real,
                     const at::Tensor& lp_fake) {
  const at::Tensor ce_real = at::logaddexp(lp_real, x_real) - x_real;  // class 1
  const at::Tensor ce_fake = at::logaddexp(lp_fake, x_fake) - lp_fake;  // class 0
  return ce_real.mean() + ce_fake.mean();
}

at::Tensor policy_log_prob(RlTrainer& trainer, const at::Tensor& obs, const at::Tensor& act,
                           bool reference_sac) {
  c10::NoGradGuard no_grad;
  if (reference_sac) {
    if (auto* sac = dynamic_cast<Sac*>(&trainer)) return sac->policy()->log_prob_raw(obs, act);
  }
  return trainer.log_prob(obs, act);
}

Airl::Airl(DemoTensors demos, const AirlConfig& config, const IlCommonConfig& common,
           const std::string& algo, const std::string& env_id)
    : RewardNetLearner("airl", std::move(demos), common, algo, env_id), config_(config) {
  VILD_CHECK(config.reward_clip > 0, "AIRL: --airl.reward-clip must be > 0, got ",
             config.reward_clip);
  init_reward_net(config.reward_clip, RewardOutput::kLinear);
}

Airl::~Airl() = default;


Metrics Airl::step(const at::Tensor& s_real, const at::Tensor& a_real, const TransitionBatch& agent,
                   RlTrainer& trainer, int64_t /*total_step*/) {
  const at::Tensor s_fake = agent_states(agent);
  const double alpha = trainer.entropy_coef();
  const at::Tensor lp_real = alpha * policy_log_prob(trainer, s_real, a_real, config_.reference_log_prob);
  const at::Tensor lp_fake = alpha * policy_log_prob(trainer, s_fake, agent.act, config_.reference_log_prob);
  const at::Tensor x_real_in = at::cat({s_real, a_real}, 1), x_fake_in = at::cat({s_fake, agent.act}, 1);
  at::Tensor x_real, x_fake;
  const PenalisedStep s = penalised_update(
      *optim_,
      [&] {
        x_real = net_->forward(x_real_in);
        x_fake = net_->forward(x_fake_in);
        return airl_loss(x_real, x_fake, lp_real, lp_fake);
      },
      [this](const at::Tensor& x) { return net_->forward(x); }, x_real_in, x_fake_in, trainer);
  const at::Tensor &loss = s.loss, &gp = s.penalty;
  return {{"airl/loss", loss.item<double>()},
          {"airl/gp", gp.item<double>()},
          {"airl/reward_real", x_real.mean().item<double>()},
          {"airl/reward_fake", x_fake.mean().item<double>()},
          {"airl/alpha_logpi_fake", lp_fake.mean().item<double>()}};
}

std::string Airl::summary_json() const {
  Json o = Json::object(), m = Json::object();
  m["reward_clip"] = config_.reward_clip;
  m["reference_log_prob"] = config_.reference_log_prob;
  m["gp_lambda"] = common_.gp_lambda;
  o["airl"] = m;
  return dump_json(o);
}



void add_options(CLI::App& app, AirlConfig& c) {
  app.add_option("--airl.reward-clip", c.reward_clip, "AIRL reward bound: x = clip sigmoid(f)")
      ->capture_default_str();
  app.add_option("--airl.reference-log-prob", c.reference_log_prob,
                 "SAC: true = the reference's log pi treating the squashed action as raw "
                 "(reference_spec 10.6); false = the correct density")
      ->capture_default_str();
}

}  // namespace vild::algo
