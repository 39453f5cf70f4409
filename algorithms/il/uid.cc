#include "algorithms/il/uid.h"

#include <CLI/CLI.hpp>
#include <torch/torch.h>

#include "algorithms/rl/rl_util.h"
#include "vild/error.h"
#include "vild/json_io.h"

namespace vild::algo {

void add_options(CLI::App& cmd, UidConfig& c) {
  cmd.add_option("--uid.alpha", c.alpha, "UID class prior alpha of the PU risk (paper 0.7)")
      ->capture_default_str();
  cmd.add_option("--uid.non-negative", c.non_negative,
                 "UID non-negative PU correction (Kiryo et al. 2017; the authors' --nn, which their "
                 "runs omit; on HalfCheetah it fails, docs/baselines.md)")
      ->capture_default_str();
  cmd.add_option("--uid.reward-clip", c.reward_clip,
                 "UID discriminator output clip (0: raw logits as GAIL)")
      ->capture_default_str();
}

UidLoss uid_loss(const at::Tensor& f_real, const at::Tensor& f_fake, double alpha,
                 bool non_negative, bool bce_negative) {
  // g: the logit of "demonstration-like"; -log D = softplus(-g), -log(1 - D) = softplus(g)
  const at::Tensor g_real = bce_negative ? -f_real : f_real;
  const at::Tensor g_fake = bce_negative ? -f_fake : f_fake;
  UidLoss r;
  // UID's PU risk (the paper's discriminator objective; the authors' UID.update_discriminator):
  // alpha E_pi[-log(1 - D)] + (E_demo[-log D] - alpha E_pi[-log D])
  r.risk_agent = alpha * at::softplus(g_fake).mean();
  r.risk_expert = at::softplus(-g_real).mean() - alpha * at::softplus(-g_fake).mean();
  r.corrected = non_negative && r.risk_expert.item<double>() < 0.0;
  // non-negative PU (Kiryo et al. 2017): a negative expert-part estimate means over-fitting;
  // step on -R_expert alone
  r.loss = r.corrected ? -r.risk_expert : r.risk_agent + r.risk_expert;
  return r;
}

Uid::Uid(DemoTensors demos, const UidConfig& config, const IlCommonConfig& common,
         const std::string& algo, const std::string& env_id)
    : RewardNetLearner("uid", std::move(demos), common, algo, env_id), config_(config) {
  VILD_CHECK(config.alpha > 0 && config.alpha < 1, "UID: --uid.alpha must be in (0, 1), got ",
             config.alpha, " (the class prior of the agent-like part of the demonstrations; the "
             "paper's 0.7)");
  VILD_CHECK(config.reward_clip >= 0, "UID: --uid.reward-clip must be >= 0, got ", config.reward_clip);
  init_reward_net(config.reward_clip, bce_reward_output(common_.bce_negative));
}

Uid::~Uid() = default;

Metrics Uid::step(const at::Tensor& s_real, const at::Tensor& a_real, const TransitionBatch& agent,
                  RlTrainer& trainer, int64_t /*total_step*/) {
  const at::Tensor x_real_in = at::cat({s_real, a_real}, 1);
  const at::Tensor x_fake_in = at::cat({agent_states(agent), agent.act}, 1);
  at::Tensor f_real, f_fake;
  UidLoss l;
  const PenalisedStep s = penalised_update(
      *optim_,
      [&] {
        f_real = net_->forward(x_real_in);
        f_fake = net_->forward(x_fake_in);
        l = uid_loss(f_real, f_fake, config_.alpha, config_.non_negative, common_.bce_negative);
        return l.loss;
      },
      [this](const at::Tensor& x) { return net_->forward(x); }, x_real_in, x_fake_in, trainer);
  const at::Tensor& gp = s.penalty;
  c10::NoGradGuard no_grad;
  return {{"uid/loss", l.loss.item<double>()},
          {"uid/gp", gp.item<double>()},
          {"uid/risk_agent", l.risk_agent.item<double>()},
          {"uid/risk_expert", l.risk_expert.item<double>()},
          {"uid/corrected", l.corrected ? 1.0 : 0.0},
          {"uid/reward_real", reward_from_output(f_real.detach(), output_).mean().item<double>()},
          {"uid/reward_fake", reward_from_output(f_fake.detach(), output_).mean().item<double>()}};
}

std::string Uid::summary_json() const {
  Json o = Json::object(), m = Json::object();
  m["alpha"] = config_.alpha;
  m["non_negative"] = config_.non_negative;
  m["reward"] = output_ == RewardOutput::kSoftplus ? "softplus" : "logsigmoid-negative";
  m["gp_lambda"] = common_.gp_lambda;
  o["uid"] = m;
  return dump_json(o);
}

}  // namespace vild::algo
