#include "algorithms/il/discriminator_learner.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include "vild/error.h"
#include "vild/rl_trainer.h"

namespace vild::algo {

RewardOutput bce_reward_output(bool bce_negative) {
  return bce_negative ? RewardOutput::kLogSigmoidNeg : RewardOutput::kSoftplus;
}

DiscriminatorLearner::DiscriminatorLearner(std::string name, DemoTensors demos,
                                           const IlCommonConfig& common, const std::string& algo,
                                           const std::string& env_id)
    : name_(std::move(name)),
      demos_(std::move(demos)),
      common_(resolve_il_common(common, algo, env_id)),
      algo_(algo),
      env_id_(env_id),
      gen_(at::make_generator<at::CPUGeneratorImpl>(common.seed)),
      reward_fn_([this](const TransitionBatch& b) { return reward(b); }) {
  VILD_CHECK(demos_.rows() > 0, name_, ": the demonstration set is empty; pass files with --demos");
}

DiscriminatorLearner::~DiscriminatorLearner() = default;

at::Tensor DiscriminatorLearner::agent_states(const TransitionBatch& agent) const {
  const int64_t ds = demos_.obs_dim();
  return agent.obs.size(1) == ds ? agent.obs : agent.obs.narrow(1, 0, ds);
}

Metrics DiscriminatorLearner::update(const TransitionBatch& agent, RlTrainer& trainer,
                                     int64_t total_step) {
  VILD_CHECK(agent.size() > 0, name_, " update: empty agent batch");
  const int64_t want = demos_.obs_dim() + context_dim();
  VILD_CHECK(agent.obs.size(1) == want && agent.act.size(1) == demos_.act_dim(), name_,
             " update: agent batch has obs/act dims ", agent.obs.size(1), "/", agent.act.size(1),
             " but expected ", want, "/", demos_.act_dim(),
             " (the demonstrations' dims plus any context); check --demos against --env");
  const at::Tensor idx = uniform_index(demos_.rows(), common_.batch_size, gen_);
  return step(demos_.states.index_select(0, idx), demos_.actions.index_select(0, idx), agent,
              trainer, total_step);
}

at::Tensor DiscriminatorLearner::penalty(const std::function<at::Tensor(const at::Tensor&)>& d,
                                         const at::Tensor& x_real, const at::Tensor& x_fake) {
  return gradient_penalty(d, x_real, x_fake, common_.gp_mode, common_.gp_lambda, common_.gp_center,
                          gen_);
}

PenalisedStep DiscriminatorLearner::penalised_update(
    torch::optim::Optimizer& optim, const std::function<at::Tensor()>& loss_fn,
    const std::function<at::Tensor(const at::Tensor&)>& d, const at::Tensor& x_real,
    const at::Tensor& x_fake, RlTrainer& trainer) {
  return gradient_penalised_step(optim, loss_fn, d, x_real, x_fake, common_.gp_mode,
                                 common_.gp_lambda, common_.gp_center, gen_, trainer.update_pool());
}

void DiscriminatorLearner::save_sub(torch::serialize::OutputArchive& archive,
                                    const std::string& key, const torch::nn::Module& m) {
  torch::serialize::OutputArchive a;
  m.save(a);
  archive.write(key, a);
}
void DiscriminatorLearner::save_sub(torch::serialize::OutputArchive& archive,
                                    const std::string& key, const torch::optim::Optimizer& o) {
  torch::serialize::OutputArchive a;
  o.save(a);
  archive.write(key, a);
}
void DiscriminatorLearner::load_sub(torch::serialize::InputArchive& archive, const std::string& key,
                                    torch::nn::Module& m) {
  torch::serialize::InputArchive a;
  archive.read(key, a);
  m.load(a);
}
void DiscriminatorLearner::load_sub(torch::serialize::InputArchive& archive, const std::string& key,
                                    torch::optim::Optimizer& o) {
  torch::serialize::InputArchive a;
  archive.read(key, a);
  o.load(a);
}

void DiscriminatorLearner::save(torch::serialize::OutputArchive& archive) const {
  archive.write("rng", gen_.get_state());
  save_state(archive);
}

void DiscriminatorLearner::load(torch::serialize::InputArchive& archive) {
  at::Tensor rng;
  archive.read("rng", rng);
  gen_.set_state(rng);
  load_state(archive);
}

RewardNetLearner::~RewardNetLearner() = default;

void RewardNetLearner::init_reward_net(double clip, RewardOutput output) {
  output_ = output;
  net_ = nets::RewardNet(demos_.obs_dim(), demos_.act_dim(), common_.hidden, common_.activation, clip);
  optim_ = std::make_unique<torch::optim::Adam>(net_->parameters(),
                                                torch::optim::AdamOptions(common_.lr));
}

at::Tensor RewardNetLearner::reward(const TransitionBatch& batch) {
  c10::NoGradGuard no_grad;
  return reward_from_output(net_->forward(agent_states(batch), batch.act), output_);
}

void RewardNetLearner::save_state(torch::serialize::OutputArchive& archive) const {
  save_sub(archive, "reward_net", *net_);
  save_sub(archive, "optim", *optim_);
}

void RewardNetLearner::load_state(torch::serialize::InputArchive& archive) {
  load_sub(archive, "reward_net", *net_);
  load_sub(archive, "optim", *optim_);
}

}  // namespace vild::algo
