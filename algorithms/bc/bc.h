// algorithms/bc/bc.h: behaviour cloning, least-squares regression of the demonstrators' noisy
// actions u on the states (reference_spec §6 "BC").
#pragma once

#include <ATen/core/Generator.h>
#include <ATen/core/Tensor.h>

#include <memory>

#include "algorithms/bc/supervised.h"

namespace torch::optim {
class Adam;
}  // namespace torch::optim

namespace vild::algo {

/// 1/2 mean_{B x d_a} (u - mu(s))^2 (mu: the tanh-bounded policy mean), a 0-dim tensor
at::Tensor bc_loss(const at::Tensor& mean, const at::Tensor& u);

class Bc final : public SupervisedLearner {
 public:
  Bc(DemoTensors demos, const BcConfig& config, const std::string& env_id);
  ~Bc() override;

  std::string name() const override { return "bc"; }
  Metrics update(int64_t step) override;
  at::Tensor act(const at::Tensor& obs) override;
  GreedyPolicy greedy_snapshot() override;
  double train_mse() override;
  std::string summary_json() const override;
  void save(torch::serialize::OutputArchive& archive) const override;
  void load(torch::serialize::InputArchive& archive) override;

  nets::GaussianPolicy& policy() { return policy_; }

 private:
  DemoTensors demos_;
  BcConfig config_;
  nets::Activation activation_;
  nets::GaussianPolicy policy_{nullptr};
  nets::GaussianPolicy snapshot_{nullptr};  // greedy_snapshot()'s frozen copy
  std::unique_ptr<torch::optim::Adam> optim_;
  at::Generator gen_;
};

}  // namespace vild::algo
