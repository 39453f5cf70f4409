#include "algorithms/rl/gaussian_on_policy.h"

#include <ATen/CPUGeneratorImpl.h>
#include <c10/core/GradMode.h>
#include <torch/optim/adam.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>

#include "algorithms/rl/rl_util.h"
#include "vild/error.h"

namespace vild::algo {

GaussianOnPolicyTrainer::GaussianOnPolicyTrainer(int obs_dim, int act_dim,
                                                 const std::vector<int64_t>& hidden,
                                                 nets::Activation activation, double log_std_init,
                                                 double value_lr, uint64_t seed)
    : gen_(at::make_generator<at::CPUGeneratorImpl>(seed)) {
  policy_ = nets::GaussianPolicy(nets::GaussianPolicyOptions(obs_dim, act_dim)
                                     .hidden(hidden)
                                     .activation(activation)
                                     .std_mode(nets::StdMode::kFree)
                                     .log_std_init(log_std_init));
  value_ = nets::ValueNet(obs_dim, hidden, activation);
  value_optim_ = std::make_unique<torch::optim::Adam>(value_->parameters(),
                                                      torch::optim::AdamOptions(value_lr));
}

GaussianOnPolicyTrainer::~GaussianOnPolicyTrainer() = default;

at::Tensor GaussianOnPolicyTrainer::act(const at::Tensor& obs, bool deterministic) {
  c10::NoGradGuard no_grad;
  if (deterministic) return policy_->greedy_action(obs);
  return policy_->sample_action(obs, gen_);
}

RlTrainer::GreedyPolicy GaussianOnPolicyTrainer::greedy_snapshot() {
  return frozen_greedy_copy(snapshot_, policy_);
}

at::Tensor GaussianOnPolicyTrainer::log_prob(const at::Tensor& obs, const at::Tensor& act) {
  c10::NoGradGuard no_grad;
  return policy_->log_prob(obs, act);
}

Metrics GaussianOnPolicyTrainer::update(ReplayBuffer& buffer, RewardFunction& reward) {
  TransitionBatch batch = buffer.all();
  const std::string who = name() == "trpo" ? "Trpo" : name() == "ppo" ? "Ppo" : name();
  VILD_CHECK(batch.size() >= 2, who, "::update: the buffer holds ", batch.size(),
             " rows; an on-policy update needs at least 2 (collect batch_size() rows first)");
  at::Tensor r;
  {
    c10::NoGradGuard no_grad;
    r = reward.reward(batch);
  }
  return update_batch(batch, r);
}

void GaussianOnPolicyTrainer::save_common(torch::serialize::OutputArchive& archive) const {
  torch::serialize::OutputArchive policy, value, optim;
  policy_->save(policy);
  value_->save(value);
  value_optim_->save(optim);
  archive.write("policy", policy);
  archive.write("value", value);
  archive.write("value_optim", optim);
  archive.write("rng", gen_.get_state());
  write_scalar(archive, "updates", static_cast<double>(updates_));
}

void GaussianOnPolicyTrainer::load_common(torch::serialize::InputArchive& archive) {
  torch::serialize::InputArchive policy, value, optim;
  archive.read("policy", policy);
  archive.read("value", value);
  archive.read("value_optim", optim);
  policy_->load(policy);
  value_->load(value);
  value_optim_->load(optim);
  at::Tensor rng;
  archive.read("rng", rng);
  gen_.set_state(rng);
  updates_ = static_cast<int64_t>(read_scalar(archive, "updates"));
}

}  // namespace vild::algo
