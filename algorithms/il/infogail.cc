#include "algorithms/il/infogail.h"

#include <CLI/CLI.hpp>

#include <torch/torch.h>

#include <cmath>

#include "algorithms/il/airl.h"
#include "algorithms/il/gail.h"
#include "algorithms/il/meirl.h"
#include "algorithms/rl/rl_util.h"
#include "vild/error.h"
#include "vild/json_io.h"
#include "vild/rl_trainer.h"

namespace vild::algo {

InfoLoss parse_info_loss(const std::string& s) {
  if (s == "bce") return InfoLoss::kBce;
  if (s == "linear") return InfoLoss::kLinear;
  if (s == "ace") return InfoLoss::kAce;
  throw Error("InfoGAIL loss: got '" + s + "', expected bce (GAIL's), linear (ME-IRL's) or ace (AIRL's)");
}

std::string to_string(InfoLoss l) {
  return l == InfoLoss::kBce ? "bce" : l == InfoLoss::kLinear ? "linear" : "ace";
}

at::Tensor infogail_posterior_loss(const at::Tensor& logits, const at::Tensor& contexts) {
  return -at::log_softmax(logits, 1).gather(1, contexts.view({-1, 1})).mean();
}

at::Tensor infogail_reward(const at::Tensor& disc_reward, const at::Tensor& logits,
                           const at::Tensor& contexts, double info_coef) {
  return disc_reward + info_coef * at::log_softmax(logits, 1).gather(1, contexts.view({-1, 1})).squeeze(1);
}

at::Tensor one_hot_contexts(const at::Tensor& contexts, int64_t k) {
  at::Tensor o = at::zeros({contexts.size(0), k}, at::kFloat);
  return o.scatter_(1, contexts.view({-1, 1}).to(at::kLong), 1.0);
}

InfoGail::InfoGail(DemoTensors demos, const InfoGailConfig& config, const IlCommonConfig& common,
                   const std::string& algo, const std::string& env_id)
    : RewardNetLearner("infogail", std::move(demos), common, algo, env_id),
      config_(config),
      k_(config.num_contexts > 0 ? config.num_contexts : demos_.num_demonstrators),
      loss_(parse_info_loss(config.loss)) {
  VILD_CHECK(k_ >= 1, "InfoGAIL: need at least one context, got ", k_,
             " (set --infogail.contexts)");
  const double clip = config.reward_clip >= 0 ? config.reward_clip : (loss_ == InfoLoss::kBce ? 0.0 : 5.0);
  VILD_CHECK(loss_ == InfoLoss::kBce || clip > 0, "InfoGAIL: the ", to_string(loss_),
             " loss needs --infogail.reward-clip > 0, got ", clip);
  const int64_t ds = demos_.obs_dim(), da = demos_.act_dim();
  init_reward_net(clip, loss_ == InfoLoss::kBce ? bce_reward_output(common_.bce_negative)
                                                : RewardOutput::kLinear);
  posterior_ = nets::Mlp(ds + da, common_.hidden, common_.activation, k_);
  posterior_optim_ = std::make_unique<torch::optim::Adam>(posterior_->parameters(),
                                                          torch::optim::AdamOptions(common_.lr));
}

InfoGail::~InfoGail() = default;

at::Tensor InfoGail::contexts_of(const TransitionBatch& batch) const {
  if (batch.ids.defined()) return batch.ids.to(at::kLong);
  VILD_CHECK(batch.obs.size(1) == demos_.obs_dim() + k_, "InfoGAIL: a batch without contexts (obs "
             "dim ", batch.obs.size(1), ", expected ", demos_.obs_dim() + k_, " with the one-hot)");
  return batch.obs.narrow(1, demos_.obs_dim(), k_).argmax(1);
}

at::Tensor InfoGail::reward(const TransitionBatch& batch) {
  c10::NoGradGuard no_grad;
  const at::Tensor x = at::cat({agent_states(batch), batch.act}, 1);
  return infogail_reward(reward_from_output(net_->forward(x), output_), posterior_->forward(x),
                         contexts_of(batch), config_.info_coef);
}

at::Tensor InfoGail::marginal_log_prob(RlTrainer& trainer, const at::Tensor& s, const at::Tensor& a) {
  const int64_t b = s.size(0);
  const at::Tensor c = at::arange(k_, at::kLong).repeat_interleave(b);  // [K B], context-major
  const at::Tensor obs = at::cat({s.repeat({k_, 1}), one_hot_contexts(c, k_)}, 1);
  const at::Tensor lp = policy_log_prob(trainer, obs, a.repeat({k_, 1}), false).view({k_, b});
  return at::logsumexp(lp, 0) - std::log(static_cast<double>(k_));
}

Metrics InfoGail::step(const at::Tensor& s_real, const at::Tensor& a_real,
                       const TransitionBatch& agent, RlTrainer& trainer, int64_t /*total_step*/) {
  const at::Tensor s_fake = agent_states(agent);
  const at::Tensor x_real_in = at::cat({s_real, a_real}, 1), x_fake_in = at::cat({s_fake, agent.act}, 1);
  at::Tensor lp_real, lp_fake;  // the ACE loss's alpha log pi (read from the trainer first)
  if (loss_ == InfoLoss::kAce) {
    c10::NoGradGuard no_grad;
    const double alpha = trainer.entropy_coef();
    lp_real = alpha * marginal_log_prob(trainer, s_real, a_real);
    lp_fake = alpha * marginal_log_prob(trainer, s_fake, agent.act);
  }
  at::Tensor out_real, out_fake;
  const PenalisedStep s = penalised_update(
      *optim_,
      [&] {
        out_real = net_->forward(x_real_in);
        out_fake = net_->forward(x_fake_in);
        switch (loss_) {
          case InfoLoss::kBce: return gail_loss(out_real, out_fake, common_.bce_negative);
          case InfoLoss::kLinear: return meirl_loss(out_real, out_fake);
          case InfoLoss::kAce: break;
        }
        return airl_loss(out_real, out_fake, lp_real, lp_fake);
      },
      [this](const at::Tensor& x) { return net_->forward(x); }, x_real_in, x_fake_in, trainer);
  const at::Tensor &loss = s.loss, &gp = s.penalty;
  // the posterior's CE step on the agent's (s, a, c)
  const at::Tensor c = contexts_of(agent);
  const at::Tensor logits = posterior_->forward(x_fake_in);
  const at::Tensor q_loss = infogail_posterior_loss(logits, c);
  optimizer_step(*posterior_optim_, q_loss);
  c10::NoGradGuard no_grad;
  return {{"infogail/loss", loss.item<double>()},
          {"infogail/gp", gp.item<double>()},
          {"infogail/posterior_loss", q_loss.item<double>()},
          {"infogail/posterior_acc", (logits.argmax(1) == c).to(at::kFloat).mean().item<double>()},
          {"infogail/reward_real", reward_from_output(out_real.detach(), output_).mean().item<double>()},
          {"infogail/reward_fake", reward_from_output(out_fake.detach(), output_).mean().item<double>()}};
}

std::string InfoGail::summary_json() const {
  Json o = Json::object(), m = Json::object();
  m["contexts"] = k_;
  m["info_coef"] = config_.info_coef;
  m["loss"] = to_string(loss_);
  m["reward_clip"] = net_->clip();
  m["gp_lambda"] = common_.gp_lambda;
  o["infogail"] = m;
  return dump_json(o);
}

void InfoGail::save_state(torch::serialize::OutputArchive& archive) const {
  RewardNetLearner::save_state(archive);
  save_sub(archive, "posterior", *posterior_);
  save_sub(archive, "posterior_optim", *posterior_optim_);
}

void InfoGail::load_state(torch::serialize::InputArchive& archive) {
  RewardNetLearner::load_state(archive);
  load_sub(archive, "posterior", *posterior_);
  load_sub(archive, "posterior_optim", *posterior_optim_);
}

void add_options(CLI::App& app, InfoGailConfig& c) {
  app.add_option("--infogail.contexts", c.num_contexts,
                 "InfoGAIL latent contexts K (0: the number of demonstrators)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--infogail.info-coef", c.info_coef, "InfoGAIL weight of log q(c|s,a) in the reward")
      ->capture_default_str();
  app.add_option("--infogail.loss", c.loss,
                 "InfoGAIL discriminator loss: bce (GAIL's), linear (ME-IRL's; the paper's SAC runs) "
                 "or ace (AIRL's with the context-marginal policy)")
      ->check(CLI::IsMember({"bce", "linear", "ace"}))
      ->capture_default_str();
  app.add_option("--infogail.reward-clip", c.reward_clip,
                 "InfoGAIL discriminator clip (-1: bce 0, linear/ace 5)")
      ->capture_default_str();
}

}  // namespace vild::algo
