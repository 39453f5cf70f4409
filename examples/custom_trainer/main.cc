// examples/custom_trainer/main.cc: a new RL trainer driven by vild's training loop.
//
// Reinforce is an on-policy trainer (vanilla policy gradient, Williams 1992): a Gaussian policy
// with a state-independent log-std, rewards-to-go with a mean baseline, one Adam step per batch
// of whole episodes. It implements vild::RlTrainer, so vild::TrainLoop collects the episodes,
// evaluates, logs and checkpoints for it; the rewards come from the RewardFunction the loop passes
// (the env's here, a learned one under an imitation method). The run is then resumed from its
// checkpoint to twice the steps, which exercises save() and load().
//   custom_trainer [run directory]   (default: ./custom_trainer_run)
#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <string>

#include "envs/registry.h"
#include "vild/rl_trainer.h"
#include "vild/run_dir.h"
#include "vild/train_loop.h"

namespace example {

class Reinforce final : public vild::RlTrainer {
 public:
  Reinforce(int obs_dim, int act_dim, uint64_t seed)
      : mean_(torch::nn::Sequential(torch::nn::Linear(obs_dim, 32), torch::nn::Tanh(),
                                    torch::nn::Linear(32, act_dim))),
        log_std_(torch::full({act_dim}, -0.5)),
        gen_(at::make_generator<at::CPUGeneratorImpl>(seed)) {
    log_std_.set_requires_grad(true);
    std::vector<torch::Tensor> params = mean_->parameters();
    params.push_back(log_std_);
    opt_ = std::make_unique<torch::optim::Adam>(params, torch::optim::AdamOptions(3e-3));
  }

  std::string name() const override { return "reinforce"; }
  bool on_policy() const override { return true; }
  int64_t batch_size() const override { return 1000; }  // 5 Pendulum episodes per update

  /// a ~ N(mu(s), sigma^2), clipped to the normalised action space [-1, 1]
  at::Tensor act(const at::Tensor& obs, bool deterministic) override {
    torch::NoGradGuard no_grad;
    const auto mu = mean_->forward(obs);
    if (deterministic) return mu.clamp(-1, 1);
    return (mu + log_std_.exp() * torch::randn(mu.sizes(), gen_)).clamp(-1, 1);
  }

  /// one policy-gradient step: maximise mean_t log pi(a_t|s_t) (G_t - mean G), G_t the reward to
  /// go within the episode (gamma 0.99); the loop hands over whole episodes in time order (one env)
  vild::Metrics update(vild::ReplayBuffer& buffer, vild::RewardFunction& reward) override {
    const vild::TransitionBatch b = buffer.all();
    const auto r = reward.reward(b).to(torch::kFloat64);
    const auto ends = (b.terminated + b.truncated).gt(0);
    const int64_t n = b.size();
    auto returns = torch::zeros({n}, torch::kFloat64);
    auto ra = r.accessor<double, 1>();
    auto ea = ends.accessor<bool, 1>();
    auto ga = returns.accessor<double, 1>();
    double g = 0;
    for (int64_t t = n - 1; t >= 0; --t) {
      if (ea[t]) g = 0;
      g = ra[t] + 0.99 * g;
      ga[t] = g;
    }
    const auto adv = (returns - returns.mean()).to(torch::kFloat32);
    const auto loss = -(log_prob_graph(b.obs, b.act) * adv).mean() / (adv.std() + 1e-8);
    opt_->zero_grad();
    loss.backward();
    opt_->step();
    ++updates_;
    return {{"reinforce/loss", loss.item<double>()},
            {"reinforce/std", log_std_.exp().mean().item<double>()}};
  }

  double entropy_coef() const override { return 0.0; }
  at::Tensor log_prob(const at::Tensor& obs, const at::Tensor& act) override {
    torch::NoGradGuard no_grad;
    return log_prob_graph(obs, act);
  }
  void seed_sampler(uint64_t seed) override { gen_.set_current_seed(seed); }

  void save(torch::serialize::OutputArchive& archive) const override {
    torch::serialize::OutputArchive net, opt;
    mean_->save(net);
    opt_->save(opt);
    archive.write("reinforce_mean", net);
    archive.write("reinforce_log_std", log_std_);
    archive.write("reinforce_opt", opt);
    archive.write("reinforce_updates", torch::tensor(updates_));
  }
  void load(torch::serialize::InputArchive& archive) override {
    torch::serialize::InputArchive net, opt;
    torch::Tensor log_std, updates;
    archive.read("reinforce_mean", net);
    archive.read("reinforce_log_std", log_std);
    archive.read("reinforce_opt", opt);
    archive.read("reinforce_updates", updates);
    mean_->load(net);
    {
      torch::NoGradGuard no_grad;
      log_std_.copy_(log_std);
    }
    opt_->load(opt);
    updates_ = updates.item<int64_t>();
  }

  int64_t updates() const { return updates_; }

 private:
  /// log N(a; mu(s), sigma^2) summed over action dims, [B], with gradient
  at::Tensor log_prob_graph(const at::Tensor& obs, const at::Tensor& act) {
    const auto mu = mean_->forward(obs);
    const auto z = (act - mu) / log_std_.exp();
    return (-0.5 * z.pow(2) - log_std_ - 0.5 * std::log(2 * M_PI)).sum(1);
  }

  torch::nn::Sequential mean_;
  torch::Tensor log_std_;
  std::unique_ptr<torch::optim::Adam> opt_;
  at::Generator gen_;
  int64_t updates_ = 0;
};

}  // namespace example

int main(int argc, char** argv) try {
  const std::string out = argc > 1 ? argv[1] : "custom_trainer_run";
  torch::manual_seed(1);
  const auto& spec = vild::envs::env_spec("Pendulum-v0");

  vild::TrainConfig cfg;
  cfg.env_id = spec.id;
  cfg.steps = 3000;
  cfg.eval_every = 1000;
  cfg.checkpoint_every = 1000;
  cfg.eval_episodes = 2;
  cfg.final_window = 1;
  cfg.progress = false;

  example::Reinforce first(spec.obs_dim, spec.act_dim, /*seed=*/1);
  const vild::TrainSummary a =
      vild::TrainLoop(cfg, first, nullptr, vild::RunDir{out}).run(/*resume=*/false);

  // a fresh trainer resumed from the run's checkpoint: load() restores the policy and its optimiser
  cfg.steps = 6000;
  example::Reinforce second(spec.obs_dim, spec.act_dim, /*seed=*/2);
  const vild::TrainSummary b =
      vild::TrainLoop(cfg, second, nullptr, vild::RunDir{out}).run(/*resume=*/true);

  std::printf(
      "%s on %s: %lld steps and %lld updates, then resumed to %lld steps and %lld updates; "
      "greedy return %.1f at %lld steps, %.1f at %lld\n",
      second.name().c_str(), spec.id.c_str(), static_cast<long long>(a.steps),
      static_cast<long long>(first.updates()), static_cast<long long>(b.steps),
      static_cast<long long>(second.updates()), a.final_score, static_cast<long long>(a.steps),
      b.final_score, static_cast<long long>(b.steps));
  // 1000-row batches of 200-step episodes: one update per 1000 steps; the resumed trainer counts
  // on from the first one's checkpoint
  const bool ok = a.steps == 3000 && b.steps == 6000 && first.updates() == 3 &&
                  second.updates() == 6 && std::isfinite(a.final_score) &&
                  std::isfinite(b.final_score);
  std::printf("%s\n", ok ? "custom_trainer: OK" : "custom_trainer: FAILED");
  return ok ? 0 : 1;
} catch (const std::exception& e) {
  std::fprintf(stderr, "custom_trainer: %s\n", e.what());
  return 1;
}
