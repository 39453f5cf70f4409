// algorithms/il/vild.h: VILD (Tangkaratt et al., ICML 2020), exactly as reference_spec §5 gives
// the authors' implementation, with the paper's forms selectable where §10 lists a divergence.
//
// Model (paper Eq. 10-11): demonstrator k's noisy action u ~ p_omega(u | a, k) = N(u | a, C_omega(k))
// around the expert's a ~ pi*(a | s) = exp(r_phi(s, a)) / Z. The variational lower bound (Eq. 12-13)
// is maximised over the posterior q_psi(a | s, u, k), the covariances omega and the reward phi;
// the policy is learned by RL on r_phi. One update() call (the reference's update_discriminator,
// spec §5.2) makes q_step (q_psi, omega) step pairs on uniform demo minibatches and one reward
// step, whose real rows come from importance sampling (Eq. 14, spec §5.5) or the first minibatch.
#pragma once

#include <ATen/core/Generator.h>
#include <ATen/core/Tensor.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "algorithms/il/il_common.h"
#include "nets/posterior.h"
#include "nets/reward_net.h"
#include "nets/demonstrator_noise.h"
#include "vild/reward_learner.h"

namespace torch::optim {
class Adam;
}  // namespace torch::optim

namespace CLI {
class App;
}  // namespace CLI

namespace vild::algo {

/// importance sampling of the reward step's real rows (spec §5.5 per_alpha)
enum class VildIs {
  kNone,          // per_alpha 0: the q-step's uniform minibatch, w = 1 ("VILD without IS")
  kFull,          // per_alpha 1: IS draw, w = 1 / (K p(k))
  kTruncated,     // per_alpha 2 (the paper's "VILD (IS)"): w = min(1, 1 / (K p(k)))
  kSamplingOnly,  // per_alpha 3: IS draw, w = 1
};
/// "none", "full", "truncated", "sampling-only"; throws otherwise
VildIs parse_vild_is(const std::string& s);
std::string to_string(VildIs is);

struct VildConfig {
  std::string is = "truncated";  // see VildIs
  /// true (reference): the IS draw returns i + pool[0] (duplicates possible, spec §10.3);
  /// false: pool[i], a true draw without replacement within the minibatch
  bool is_reference_draw = true;
  /// "auto" (linear 5 sigmoid(f) for MuJoCo; logsigmoid for Pendulum/LunarLander, as the paper's
  /// runs), "linear" or "logsigmoid" (BCE loss; reward softplus(f) or, with bce_negative,
  /// log sigmoid(-f))
  std::string reward = "auto";
  double reward_clip = 5.0;   // the linear reward's bound
  int q_step = -1;            // -1: 10 on-policy, 1 off-policy (spec §2.2)
  double q_step_until = 0.25; // q_step while total_step <= this * max_steps, then 1 (spec §2.5)
  std::string psi_std = "auto";  // "auto" (free on-policy, state off-policy), "free", "state"
  double psi_lr = 3e-4;          // learning_rate_pv
  double psi_coef = 1.0;
  /// 0.001 (mean(mu^2) + mean(log sigma^2)) regulariser of the q_psi loss (reference; paper: 0)
  double psi_penalty = 1e-3;
  /// multiply the q_psi loss by min(C) of the minibatch (reference; paper: false)
  bool min_cov_scale = true;
  /// weight of q_psi's entropy: < 0 = the RL trainer's entropy coefficient (reference: 1e-4
  /// TRPO/PPO, the learned alpha for SAC); the paper's Eq. 13 has 1
  double entropy_weight = -1;
  /// Sigma_k = noise_t^2 I: the executed-action perturbation and the trace term (spec §2.4, §5.4)
  double noise_t = 1e-8;
  int bc_steps = 1000;           // q_psi behaviour-cloning pre-training steps (spec §5.7)
  std::string noise = "gaussian";  // p_omega: "gaussian" (Eq. 11) or "laplace" (footnote 2)
  double omega_init = -1.0;
  bool antithetic = true;        // q_psi step's antithetic samples (always on in the reference)
  /// the IS distribution p(k): "geo-mean" (reference, spec §5.5: proportional to
  /// 1 / exp(mean_d omega[:, k])) or "paper" (Eq. 14: proportional to ||vec C_k^-1||_1 =
  /// sum_d 1 / c_kd; the two agree for d_a = 1)
  std::string is_distribution = "geo-mean";
  /// q_psi's samples: "tanh" (reference, spec §5.1: a~ = tanh(mu + sigma eps) with the
  /// tanh-bounded mu, a tanh of a tanh) or "gaussian" (the paper's Eq. 12: a~ = mu + sigma eps,
  /// N(a~ | mu, sigma^2) without the squash correction; mu stays tanh-bounded)
  std::string posterior = "tanh";
};

/// the q_psi / omega / reward losses as free functions (spec §5.3-5.6), on tiny tensors

/// q_psi loss (spec §5.3; Eq. 13's psi terms): with a~ [2B, d] (or [B, d]) sampled from q_psi
/// and c [B, d] the detached covariances repeated to a~'s rows (here: c_rows [R, d]),
///   E = mean_{R x d} data_term(u, a~, c)          (the noise model's -log p term, 1/2 (u-a)^2/c)
///   R = mean_R r(s, a~) - entropy_weight mean_R log q(a~)
///   loss = -(R / d / psi_coef - E) (min(c) if min_cov_scale) + penalty (mean mu^2 + mean logstd^2)
/// reward_rows [R] = r(s, a~), log_q [R], data_term [R, d]
at::Tensor vild_psi_loss(const at::Tensor& reward_rows, const at::Tensor& log_q,
                         const at::Tensor& data_term, const at::Tensor& cov_rows,
                         const at::Tensor& mean, const at::Tensor& log_std, double entropy_weight,
                         double psi_coef, double penalty, bool min_cov_scale);

/// omega loss (spec §5.4; Eq. 13's omega terms): mean(data_term) - 1/2 noise_t^2 mean(1/c)
/// + mean(log_norm) with data_term, log_norm, cov all [B, d] (with gradient to omega)
at::Tensor vild_omega_loss(const at::Tensor& data_term, const at::Tensor& log_norm,
                           const at::Tensor& cov, double noise_t);

/// linear reward loss (spec §5.6): -(mean(w x_real) - mean(x_fake)); x = 5 sigmoid(f).
/// With all covariances 0 (a~ = u, w = 1) this is ME-IRL's loss (paper §3.5)
at::Tensor vild_linear_reward_loss(const at::Tensor& x_real, const at::Tensor& x_fake,
                                   const at::Tensor& weight);

/// BCE reward loss (spec §5.6): mean(w BCE(f_real, real_label)) + mean(BCE(f_fake, 1 - real_label))
at::Tensor vild_bce_reward_loss(const at::Tensor& f_real, const at::Tensor& f_fake,
                                const at::Tensor& weight, bool bce_negative);

/// the importance-sampling distribution p(k) proportional to 1 / geo_mean_cov(k) (spec §5.5;
/// the paper writes ||vec(C^-1(k))||_1, equal for d_a = 1) and the weights per k:
/// full 1 / (K p(k)), truncated min(1, that), none / sampling-only 1
struct IsDistribution {
  at::Tensor probs;    // [K]
  at::Tensor weights;  // [K]
};
IsDistribution vild_is_distribution(const at::Tensor& geo_mean_cov, VildIs mode);
/// the same with p(k) proportional to a given positive score [K] (1 / geo_mean_cov for the
/// reference, ||vec C_k^-1||_1 for the paper's Eq. 14)
IsDistribution vild_is_distribution_from_score(const at::Tensor& score, VildIs mode);

/// B row indices by the IS draw of spec §5.5: k ~ p per row, then a position i uniform in k's
/// remaining pool; the row is i + pool[0] (reference_draw) or pool[i], then removed from the pool
at::Tensor vild_is_draw(const std::vector<std::vector<int64_t>>& demonstrator_rows, const at::Tensor& probs,
                        int64_t b, bool reference_draw, at::Generator& gen, at::Tensor* ks = nullptr);

class Vild final : public RewardLearner {
 public:
  /// algo: the RL trainer's name (q_step, psi_std and the common defaults depend on it);
  /// max_steps: the run's env steps (the q_step schedule)
  Vild(DemoTensors demos, const VildConfig& config, const IlCommonConfig& common,
       const std::string& algo, const std::string& env_id, int64_t max_steps);
  ~Vild() override;

  std::string name() const override { return "vild"; }
  int updates_per_rl_update(bool on_policy) const override { return on_policy ? common_.d_step : 1; }
  Metrics pretrain() override;
  Metrics update(const TransitionBatch& agent, RlTrainer& trainer, int64_t total_step) override;
  /// the next update's first (q_psi, omega) pair on its uniform index (spec §5.2 step 1), with
  /// the trainer's entropy coefficient as it is now; update() then starts after it
  void prepare_next_update(RlTrainer& trainer) override;
  bool prepares_next_update() const override { return true; }
  RewardFunction& reward_function() override { return reward_fn_; }
  void perturb_executed_actions(at::Tensor& actions) override;

  std::vector<std::string> progress_columns() const override;
  std::vector<double> progress_values() const override;
  std::string summary_json() const override;
  std::string final_report() const override;

  void save(torch::serialize::OutputArchive& archive) const override;
  void load(torch::serialize::InputArchive& archive) override;

  // ---- pieces (public for tests and benchmarks) ----
  /// one q_psi step on demo rows idx; returns the loss
  double psi_step(const at::Tensor& idx, double entropy_weight);
  /// one omega step on demo rows idx; returns the loss
  double omega_step(const at::Tensor& idx);
  /// the reward step's real rows and weights (IS or the given uniform idx)
  std::pair<at::Tensor, at::Tensor> reward_rows(const at::Tensor& uniform_idx);
  /// the learned reward r(s, a) [B] without gradient
  at::Tensor reward(const at::Tensor& obs, const at::Tensor& act);
  /// q_step at a total step: q_step while total_step <= q_step_switch(), then 1 (spec §2.5)
  int q_step_at(int64_t total_step) const;
  /// the last total step with the full q_step: q_step_until * max_steps of the run that started
  /// it (a checkpoint keeps it, so resuming with another --steps keeps the schedule)
  double q_step_switch() const { return q_step_switch_; }
  /// one sample of q_psi (the configured posterior form) with the learner's generator
  nets::PolicySample sample_posterior(const at::Tensor& s, const at::Tensor& u, const at::Tensor& k,
                                      bool antithetic);

  /// the estimated covariances: arithmetic mean over action dims per k [K] (what the logs show),
  /// as of the last update (before a first pair prepare_next_update has made for the next one)
  std::vector<double> cov_estimate() const;
  const std::vector<double>& cov_true() const { return demos_.true_cov; }

  nets::RewardNet& reward_net() { return reward_net_; }
  nets::DemonstratorNoise& noise() { return noise_; }
  nets::Posterior& posterior() { return posterior_; }
  const DemoTensors& demos() const { return demos_; }
  at::Generator& generator() { return gen_; }
  RewardOutput reward_output() const { return output_; }
  VildIs is_mode() const { return is_; }
  const ResolvedIlCommon& common() const { return common_; }

 private:
  DemoTensors demos_;
  VildConfig config_;
  ResolvedIlCommon common_;
  std::string algo_;
  int64_t max_steps_;
  VildIs is_;
  RewardOutput output_;
  int q_step_;
  double q_step_switch_;
  bool paper_is_ = false, gaussian_posterior_ = false;
  nets::RewardNet reward_net_{nullptr};
  nets::DemonstratorNoise noise_{nullptr};
  nets::Posterior posterior_{nullptr};
  std::unique_ptr<torch::optim::Adam> reward_optim_, noise_optim_, psi_optim_;
  std::vector<at::Tensor> psi_params_;
  at::Generator gen_;
  at::Generator perturb_gen_;  // perturb_executed_actions' own stream
  FunctionReward reward_fn_;
  // an update's first (q_psi, omega) pair: its uniform index (the reward step's too without
  // IS), losses and wall times
  struct FirstPair {
    at::Tensor idx;
    double psi_loss = 0, omega_loss = 0, psi_s = 0, omega_s = 0;
    std::vector<double> cov_before;  // cov_estimate() before its omega step
  };
  std::vector<double> current_cov_estimate() const;
  FirstPair first_pair(double entropy_weight);
  double entropy_weight(const RlTrainer& trainer) const;
  std::optional<FirstPair> prepared_;  // by prepare_next_update, for the next update()
  bool pretrained_ = false;
};

/// registers VILD's options (--is, --reward, --vild.*) bound to `config` (help texts and defaults beside the fields)
void add_options(CLI::App& app, VildConfig& config);

}  // namespace vild::algo
