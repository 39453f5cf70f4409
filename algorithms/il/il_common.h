// algorithms/il/il_common.h: what every reward-learning imitation method shares (spec §4.1-4.3):
// the demonstrations as tensors, the uniform index sampler, the reward outputs of the
// discriminator, the BCE losses, the gradient penalty, and the common configuration.
#pragma once

#include <ATen/core/Generator.h>
#include <ATen/core/Tensor.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "nets/mlp.h"
#include "vild/json_io.h"
#include "vild/reward_function.h"

namespace torch::serialize {
class OutputArchive;
class InputArchive;
}  // namespace torch::serialize

namespace torch::optim {
class Optimizer;
}  // namespace torch::optim

namespace vild {
class Demonstrations;
class TaskPool;
}  // namespace vild

namespace CLI {
class App;
}  // namespace CLI

namespace vild::algo {

/// the demonstrations of a run as float32 / int64 tensors (spec §4.1: no normalisation, no
/// clipping; files concatenated in level order, demonstrator k = file k by default)
struct DemoTensors {
  at::Tensor states;   // [N, obs_dim]
  at::Tensor actions;  // [N, act_dim] the demonstrators' (noisy) actions u
  at::Tensor ids;      // [N] int64, demonstrator k of each row
  int64_t num_demonstrators = 0;
  std::vector<std::vector<int64_t>> demonstrator_rows;  // global row indices of each k (contiguous)
  /// the true noise variance sigma_k^2 of each k where the data says it (the noise level of the
  /// file attributes or name, squared), NaN where unknown
  std::vector<double> true_cov;
  std::vector<std::string> noise_models;  // per k ("normal", "SDNTN", ... or "")
  int64_t rows() const { return states.defined() ? states.size(0) : 0; }
  int64_t obs_dim() const { return states.size(1); }
  int64_t act_dim() const { return actions.size(1); }
};
DemoTensors make_demo_tensors(const Demonstrations& demos);

/// the reference's index_sampler (spec §4.1): randperm(N)[:B], B distinct rows uniform over rows
at::Tensor uniform_index(int64_t n, int64_t b, at::Generator& gen);

/// what the discriminator's output means as a reward (spec §4.2, 4.5, 5.6)
enum class RewardOutput {
  kLinear,       // x = clip * sigmoid(f) is the reward (ME-IRL, AIRL, VILD linear)
  kSoftplus,     // BCE with real = 1: reward -log sigmoid(-f) = softplus(f) > 0
  kLogSigmoidNeg // BCE with bce_negative (real = 0): reward log sigmoid(-f) < 0
};
/// the RL reward from the discriminator output x (x = f for the BCE kinds)
at::Tensor reward_from_output(const at::Tensor& x, RewardOutput kind);

/// mean BCE-with-logits of f against a constant label (0 or 1), optionally weighted per row
/// (mean of w * loss)
at::Tensor bce_logits(const at::Tensor& f, double label, const at::Tensor& weight = {});

/// the gradient penalty's interpolation (spec §4.3)
enum class GpMode { kMix, kReal, kFake };
GpMode parse_gp_mode(const std::string& s);
std::string to_string(GpMode m);

/// lambda * mean_rows((||grad_x D(x^)||_2 - center)^2) (spec §4.3). x_real, x_fake: [s, a] rows
/// (detached here); the larger set is subsampled without replacement to the size of the smaller;
/// kMix: x^ = alpha x_real + (1 - alpha) x_fake with alpha ~ U(0, 1) per row. d maps rows to
/// [R] outputs (the network's forward including its output transform). Returns a 0-dim tensor
/// with graph (zero without graph when lambda is 0).
at::Tensor gradient_penalty(const std::function<at::Tensor(const at::Tensor&)>& d,
                            const at::Tensor& x_real, const at::Tensor& x_fake, GpMode mode,
                            double lambda, double center, at::Generator& gen);
/// the two halves of gradient_penalty: the rows x^ it evaluates (every random draw; undefined
/// when lambda is 0) ...
at::Tensor gradient_penalty_rows(const at::Tensor& x_real, const at::Tensor& x_fake, GpMode mode,
                                 double lambda, at::Generator& gen);
/// ... and lambda * mean((||grad D(x^)|| - center)^2) on them (no random draw; zero when x^ is
/// undefined)
at::Tensor gradient_penalty_at(const std::function<at::Tensor(const at::Tensor&)>& d,
                               const at::Tensor& xh, double lambda, double center);

/// the values of a penalised_step
struct PenalisedStep {
  at::Tensor loss, penalty;  // 0-dim, detached
};
/// one step of `optim` on loss_fn() + penalty_fn() with the two gradients taken apart: loss_fn's
/// graph on the calling thread, penalty_fn's as a task of `pool` (beside it when the pool has a
/// second thread; nullptr or one thread: after it), summed per parameter (loss + penalty) and
/// stepped. The same bits on any number of threads. Each function builds its graph from the
/// current parameters and returns a 0-dim tensor; neither may draw random numbers (draw first:
/// gradient_penalty_rows) nor change shared state.
PenalisedStep penalised_step(torch::optim::Optimizer& optim, const std::function<at::Tensor()>& loss_fn,
                             const std::function<at::Tensor()>& penalty_fn, TaskPool* pool);
/// penalised_step with gradient_penalty(d, x_real, x_fake, ...) as the penalty: its rows drawn
/// from gen first, then the two graphs. loss_fn must not draw from gen.
PenalisedStep gradient_penalised_step(torch::optim::Optimizer& optim,
                                      const std::function<at::Tensor()>& loss_fn,
                                      const std::function<at::Tensor(const at::Tensor&)>& d,
                                      const at::Tensor& x_real, const at::Tensor& x_fake, GpMode mode,
                                      double lambda, double center, at::Generator& gen,
                                      TaskPool* pool);

/// the options every reward-learning method shares (spec §0.1, §4.3)
struct IlCommonConfig {
  /// discriminator / posterior widths and activation; empty hidden = the RL trainer's (spec §0.1)
  std::vector<int64_t> hidden;
  std::string activation;  // "" = the RL trainer's: tanh for TRPO, relu for PPO and SAC
  double lr = 3e-4;        // learning_rate_d (discriminator, demonstrator noise, InfoGAIL posterior)
  double gp_lambda = -1;   // -1 = the reference's: 10, 0 when the RL method is PPO
  GpMode gp_mode = GpMode::kMix;
  double gp_center = 1.0;
  int64_t batch_size = 256;  // demonstration rows per update
  int d_step = 5;            // reward updates per on-policy RL update (off-policy: 1)
  /// the reward's output: "auto" (the method's / env's default), "linear" or "logsigmoid"
  std::string reward = "auto";
  /// -1 = auto (LunarLander: 1), 0: real label 1, reward softplus(f); 1: real label 0, reward
  /// log sigmoid(-f) (spec §4.5)
  int bce_negative = -1;
  uint64_t seed = 1;
};

/// the common options with the "auto" values resolved for an env and RL trainer
struct ResolvedIlCommon {
  std::vector<int64_t> hidden;
  nets::Activation activation = nets::Activation::kTanh;
  double lr = 3e-4;
  double gp_lambda = 10;
  GpMode gp_mode = GpMode::kMix;
  double gp_center = 1.0;
  int64_t batch_size = 256;
  int d_step = 5;
  bool bce_negative = false;
  uint64_t seed = 1;
};
/// resolves hidden/activation (from the trainer), gp_lambda (0 under PPO) and bce_negative
/// (LunarLander); `algo` is "trpo", "ppo" or "sac"
ResolvedIlCommon resolve_il_common(const IlCommonConfig& c, const std::string& algo,
                                   const std::string& env_id);

// ---- reporting the noise model's covariances (VILD, BC-D) ----

/// with more demonstrators, progress.csv gets cov_min, cov_mean, cov_max instead of one column each
constexpr int64_t kMaxCovColumns = 100;
/// "cov_k0" ... "cov_k{K-1}" (or the three summary columns)
std::vector<std::string> cov_columns(int64_t num_demonstrators);
/// the values of cov_columns() for estimates est [K]
std::vector<double> cov_column_values(const std::vector<double>& est);
/// sets cov_estimate, cov_true (null where unknown) and cov_spearman in `summary`
void set_cov_summary(Json& summary, const std::vector<double>& est, const std::vector<double>& truth);
/// the end-of-run table: the estimates next to the truth per demonstrator, with the rank correlation
std::string cov_report(const std::string& who, const std::vector<double>& est, const DemoTensors& demos);

/// the learners' learned rewards (vild/reward_function.h)
using vild::FunctionReward;

/// registers the --il.* options every reward-learning method shares bound to `config` (help texts and defaults beside the fields)
void add_options(CLI::App& app, IlCommonConfig& config);

}  // namespace vild::algo
