// algorithms/bc/bcnd.h: BCND, behavioral cloning from noisy demonstrations (Sasaki & Yamashina,
// ICLR 2021). Offline: an ensemble of K Gaussian BC policies pi_1..pi_K trained in rounds; in
// round m each pi_k maximises the paper's generalised BC objective
//   E_{(s,a) ~ D}[ R(s, a) log pi_k(a | s) ],   R(s, a) = pi_old(a | s) = 1/K sum_k' pi_k'^{m-1}(a | s)
// with pi_old the ensemble of the previous round (frozen at the round's start) and R = 1 in the
// first round (plain maximum-likelihood BC). Rows the previous ensemble finds unlikely (the
// non-optimal demonstrators' actions, away from the dominant mode) lose weight round by round.
// The output policy is the ensemble; its test action here is the mean of the K means.
//
// Choices of this implementation (the paper leaves them open or we could not check them): the
// policies are warm-started from the previous round (not re-initialised); the weights R are
// normalised to mean 1 over each minibatch (B softmax(log R)) so the step size does not depend on
// the density's scale, which for continuous actions can be far from 1; one minibatch per step is
// shared by the K policies (their diversity comes from their initialisations).
#pragma once

#include <ATen/core/Generator.h>
#include <ATen/core/Tensor.h>

#include <memory>
#include <vector>

#include "algorithms/bc/supervised.h"

namespace torch::optim {
class Adam;
}  // namespace torch::optim

namespace CLI {
class App;
}  // namespace CLI

namespace vild::algo {

/// log R(s, a) [B] = log (1/K sum_k pi_k(a | s)) from the old policies' log-densities [K, B]
at::Tensor bcnd_log_weights(const at::Tensor& old_log_probs);

/// the minibatch weights w [B] = B softmax(log R) (mean 1); an undefined log R gives ones
at::Tensor bcnd_weights(const at::Tensor& log_r, int64_t rows);

/// the negated objective of one policy: -mean(w * log pi_k(a | s)), w detached
at::Tensor bcnd_loss(const at::Tensor& log_prob, const at::Tensor& weights);

/// registers --bcnd.* on `cmd` (`vild bc --method bcnd`)
void add_options(CLI::App& cmd, BcndConfig& c);

class Bcnd final : public SupervisedLearner {
 public:
  Bcnd(DemoTensors demos, const BcConfig& config, const std::string& env_id);
  ~Bcnd() override;

  std::string name() const override { return "bcnd"; }
  Metrics update(int64_t step) override;
  /// the ensemble's test action: the mean of the K policies' means
  at::Tensor act(const at::Tensor& obs) override;
  GreedyPolicy greedy_snapshot() override;
  double train_mse() override;
  std::vector<std::string> progress_columns() const override { return {"bcnd_round"}; }
  std::vector<double> progress_values() const override { return {static_cast<double>(round_)}; }
  std::string summary_json() const override;
  void save(torch::serialize::OutputArchive& archive) const override;
  void load(torch::serialize::InputArchive& archive) override;

  std::vector<nets::GaussianPolicy>& policies() { return policies_; }
  int64_t round() const { return round_; }
  /// the weights update() gives the demonstration rows idx [B] as a minibatch: R(s, a)
  /// normalised to mean 1 over them (ones in round 0)
  at::Tensor weights(const at::Tensor& idx) const;

 private:
  void start_round(int64_t round);
  /// log R of every demonstration row under the frozen ensemble (undefined in round 0)
  void refresh_log_r();
  at::Tensor ensemble_mean(std::vector<nets::GaussianPolicy>& ps, const at::Tensor& obs);

  DemoTensors demos_;
  BcConfig config_;
  nets::Activation activation_;
  std::vector<nets::GaussianPolicy> policies_, old_, snapshot_;
  std::vector<std::unique_ptr<torch::optim::Adam>> optims_;
  at::Generator gen_;
  int64_t round_ = 0;
  at::Tensor log_r_;  // [N], refreshed when a round starts and on load
};

}  // namespace vild::algo
