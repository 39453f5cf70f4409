#include "algorithms/bc/bcnd.h"

#include <ATen/CPUGeneratorImpl.h>
#include <CLI/CLI.hpp>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "algorithms/rl/rl_util.h"
#include "nets/module_utils.h"
#include "vild/error.h"
#include "vild/json_io.h"

namespace vild::algo {

void add_options(CLI::App& cmd, BcndConfig& c) {
  cmd.add_option("--bcnd.ensemble", c.ensemble, "BCND ensemble size K")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--bcnd.round-steps", c.round_steps,
                 "BCND gradient steps per round (pi_old is refreshed every round)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
}

at::Tensor bcnd_log_weights(const at::Tensor& old_log_probs) {
  VILD_CHECK(old_log_probs.dim() == 2, "BCND: old log-densities must be [K, B], got ",
             old_log_probs.sizes());
  // R(s, a) = 1/K sum_k pi_k^old(a | s), in log space
  return at::logsumexp(old_log_probs, {0}) - std::log(static_cast<double>(old_log_probs.size(0)));
}

at::Tensor bcnd_weights(const at::Tensor& log_r, int64_t rows) {
  if (!log_r.defined()) return at::ones({rows});
  // proportional to R (the paper's weights), scaled to mean 1 over the minibatch
  return at::softmax(log_r.detach(), 0) * static_cast<double>(log_r.size(0));
}

at::Tensor bcnd_loss(const at::Tensor& log_prob, const at::Tensor& weights) {
  // BCND's generalised BC objective E_D[R(s, a) log pi(a | s)], maximised
  return -(weights.detach() * log_prob).mean();
}

Bcnd::Bcnd(DemoTensors demos, const BcConfig& config, const std::string& env_id)
    : demos_(std::move(demos)),
      config_(config),
      activation_(resolve_bc_activation(config.activation, env_id)),
      gen_(at::make_generator<at::CPUGeneratorImpl>(config.seed)) {
  const auto& c = config_.bcnd;
  VILD_CHECK(c.ensemble >= 1, "--bcnd.ensemble must be >= 1, got ", c.ensemble);
  VILD_CHECK(c.round_steps >= 1, "--bcnd.round-steps must be >= 1, got ", c.round_steps,
             " (gradient steps per round; 1M steps / 200000 = the 5 rounds used here by default)");
  const auto opts = torch::optim::AdamOptions(config_.lr).weight_decay(config_.weight_decay);
  for (int64_t k = 0; k < c.ensemble; ++k) {
    // independently initialised (the global torch stream advances between them)
    policies_.push_back(make_bc_policy(demos_.obs_dim(), demos_.act_dim(), config_, activation_));
    optims_.push_back(std::make_unique<torch::optim::Adam>(policies_.back()->parameters(), opts));
  }
  nets::GlobalRngGuard keep;  // the frozen copies' init must not move the global stream
  for (int64_t k = 0; k < c.ensemble; ++k) {
    old_.push_back(nets::GaussianPolicy(policies_[static_cast<size_t>(k)]->options()));
    for (auto& p : old_.back()->parameters()) p.requires_grad_(false);
  }
}

Bcnd::~Bcnd() = default;

void Bcnd::start_round(int64_t round) {
  // pi_old := the ensemble as the previous round left it
  for (size_t k = 0; k < policies_.size(); ++k) nets::hard_update(*old_[k], *policies_[k]);
  round_ = round;
  refresh_log_r();
}

void Bcnd::refresh_log_r() {
  // pi_old is frozen for the whole round, so R(s, a) of every row is computed once here, not on
  // every minibatch (in chunks, to bound the memory on large data sets)
  log_r_ = at::Tensor();
  if (round_ == 0) return;
  c10::NoGradGuard no_grad;
  constexpr int64_t kChunk = 16384;
  std::vector<at::Tensor> parts;
  for (int64_t start = 0; start < demos_.rows(); start += kChunk) {
    const int64_t len = std::min(kChunk, demos_.rows() - start);
    const at::Tensor s = demos_.states.narrow(0, start, len), u = demos_.actions.narrow(0, start, len);
    parts.push_back(bcnd_log_weights(nets::ensemble_log_prob(old_, s, u)));
  }
  log_r_ = at::cat(parts);
}

at::Tensor Bcnd::weights(const at::Tensor& idx) const {
  return bcnd_weights(log_r_.defined() ? log_r_.index_select(0, idx) : at::Tensor(), idx.size(0));
}

Metrics Bcnd::update(int64_t step) {
  const int64_t round = step / config_.bcnd.round_steps;
  if (round != round_) start_round(round);
  const at::Tensor idx = uniform_index(demos_.rows(), config_.batch_size, gen_);
  const at::Tensor s = demos_.states.index_select(0, idx), u = demos_.actions.index_select(0, idx);
  const at::Tensor w = weights(idx);
  // the K members' losses in one batched pass; their sum's gradient is each member's own
  const at::Tensor lp = nets::ensemble_log_prob(policies_, s, u);
  std::vector<at::Tensor> losses;
  for (int64_t k = 0; k < lp.size(0); ++k) losses.push_back(bcnd_loss(lp[k], w));
  const at::Tensor loss = at::stack(losses);
  for (auto& o : optims_) o->zero_grad();
  loss.sum().backward();
  for (auto& o : optims_) step_optimizer(*o);
  return {{"bcnd/loss", loss.mean().item<double>()},
          {"bcnd/round", static_cast<double>(round_)},
          {"bcnd/weight_max", w.max().item<double>()}};
}

at::Tensor Bcnd::ensemble_mean(std::vector<nets::GaussianPolicy>& ps, const at::Tensor& obs) {
  c10::NoGradGuard no_grad;
  at::Tensor m = ps[0]->greedy_action(obs);
  for (size_t k = 1; k < ps.size(); ++k) m = m + ps[k]->greedy_action(obs);
  return m / static_cast<double>(ps.size());
}

at::Tensor Bcnd::act(const at::Tensor& obs) {
  return apply_test_action(ensemble_mean(policies_, obs), config_.test_action);
}

SupervisedLearner::GreedyPolicy Bcnd::greedy_snapshot() {
  if (snapshot_.empty()) {
    nets::GlobalRngGuard keep;
    for (auto& p : policies_) {
      snapshot_.push_back(nets::GaussianPolicy(p->options()));
      for (auto& q : snapshot_.back()->parameters()) q.requires_grad_(false);
    }
  }
  for (size_t k = 0; k < policies_.size(); ++k) nets::hard_update(*snapshot_[k], *policies_[k]);
  return [this, copies = snapshot_, a = config_.test_action](const at::Tensor& obs) mutable {
    return apply_test_action(ensemble_mean(copies, obs), a);
  };
}

double Bcnd::train_mse() {
  c10::NoGradGuard no_grad;
  return (0.5 * (demos_.actions - ensemble_mean(policies_, demos_.states)).pow(2).mean()).item<double>();
}

std::string Bcnd::summary_json() const {
  Json o = Json::object(), b = Json::object();
  b["test_action"] = to_string(config_.test_action);
  b["activation"] = nets::to_string(activation_);
  b["demonstrators"] = demos_.num_demonstrators;
  b["demo_rows"] = demos_.rows();
  b["ensemble"] = config_.bcnd.ensemble;
  b["round_steps"] = config_.bcnd.round_steps;
  b["rounds_started"] = round_ + 1;
  o["bc"] = b;
  return dump_json(o);
}

void Bcnd::save(torch::serialize::OutputArchive& archive) const {
  auto sub = [&](const std::string& key, const auto& saveable) {
    torch::serialize::OutputArchive a;
    saveable.save(a);
    archive.write(key, a);
  };
  for (size_t k = 0; k < policies_.size(); ++k) {
    // policy 0 is also "policy": what `vild eval` / `vild export` of a BC run read
    sub(k == 0 ? std::string("policy") : "policy" + std::to_string(k), *policies_[k]);
    sub("optim" + std::to_string(k), *optims_[k]);
    sub("old" + std::to_string(k), *old_[k]);
  }
  archive.write("rng", gen_.get_state());
  write_scalar(archive, "round", static_cast<double>(round_));
  write_scalar(archive, "ensemble", static_cast<double>(policies_.size()));
}

void Bcnd::load(torch::serialize::InputArchive& archive) {
  auto sub = [&](const std::string& key, auto& loadable) {
    torch::serialize::InputArchive a;
    archive.read(key, a);
    loadable.load(a);
  };
  const auto k_saved = static_cast<size_t>(read_scalar(archive, "ensemble"));
  VILD_CHECK(k_saved == policies_.size(), "BCND: the checkpoint holds an ensemble of ", k_saved,
             " policies but --bcnd.ensemble is ", policies_.size(), "; resume with the same value");
  for (size_t k = 0; k < policies_.size(); ++k) {
    sub(k == 0 ? std::string("policy") : "policy" + std::to_string(k), *policies_[k]);
    sub("optim" + std::to_string(k), *optims_[k]);
    sub("old" + std::to_string(k), *old_[k]);
  }
  at::Tensor rng;
  archive.read("rng", rng);
  gen_.set_state(rng);
  round_ = static_cast<int64_t>(read_scalar(archive, "round"));
  refresh_log_r();
}

}  // namespace vild::algo
