// algorithms/rl/trpo.h: TRPO as in the reference (spec §3.2, PyTorch-RL lineage).
//
// One update: V(s) -> GAE (§3.1) -> value regression first (3 epochs, minibatch 128, Adam) ->
// natural-gradient policy step: CG on the analytic Gaussian Fisher, step scaled to max_kl,
// backtracking line search on the surrogate. The pieces are free functions for testing.
#pragma once

#include <ATen/core/Generator.h>
#include <ATen/core/Tensor.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "algorithms/rl/gae.h"
#include "algorithms/rl/gaussian_on_policy.h"
#include "nets/gaussian_policy.h"
#include "nets/value_net.h"
#include "vild/rl_trainer.h"
#include "vild/task_pool.h"

namespace torch::optim {
class Adam;
}  // namespace torch::optim

namespace CLI {
class App;
}  // namespace CLI

namespace vild::algo {

struct TrpoConfig {
  std::vector<int64_t> hidden = {100, 100};               // policy and value widths (spec §0.1)
  nets::Activation activation = nets::Activation::kTanh;  // relu for robosuite
  double log_std_init = 0.0;         // --log_std: free log-std vector init (sigma 1)
  double gamma = 0.995;              // spec §2.2
  double lambda = 0.97;              // gae_tau
  bool bootstrap_truncated = false;  // false = reference (time limit = terminal), see GaeOptions
  double value_lr = 3e-4;            // learning_rate_pv
  int value_epochs = 3;              // value regression first, spec §3.2 (b)
  int64_t value_minibatch = 128;
  int cg_iters = 10;
  double cg_residual_tol = 1e-10;  // stop when r^T r < tol
  double damping = 0.1;
  double max_kl = 0.01;
  int max_backtracks = 10;    // step fractions 0.5^k, k = 0..9
  double accept_ratio = 0.1;  // accept when actual / expected improvement > 0.1
  double entropy_coef = 1e-4;
  /// true (reference, spec §10.2): the Fisher product adds 2 v on the first N * d_a flat entries
  /// (the log-std block and the parameters after it); false (corrected): 2 v on the d_a log-std
  /// entries only
  bool fisher_damping_bug = true;
  /// 1 (reference): Fisher products over the whole batch. k > 1: over every k-th row (the
  /// subsampled Fisher of Schulman's TRPO / OpenAI baselines; ~k times cheaper CG, a deviation
  /// from the reference). The surrogate gradient always uses the whole batch.
  int fisher_stride = 1;
  /// true: shs = 1/2 x^T F x of the CG solution x from CG's own residual, x^T (b - r) (F x = b - r,
  /// the same quantity up to float rounding, one Fisher product fewer per update); false: the
  /// reference's extra product F x
  bool shs_from_cg = true;
  /// threads of one update, the caller's included: the value regression runs beside the policy
  /// step, and each Fisher product's two row halves run in parallel. The results do not depend
  /// on it (the halves are always summed in the same order).
  int update_threads = 1;
  int64_t batch_size = 1000;  // big_batch_size: minimum rows per update
  uint64_t seed = 1;
  /// throws vild::Error naming the first invalid field
  void validate() const;
};

// ---- pieces (free functions, testable on tiny tensors) ----

/// solves A x = b by conjugate gradients from x0 = 0; stops after `iters` iterations or when the
/// residual r^T r < residual_tol (spec §3.2)
at::Tensor conjugate_gradient(const std::function<at::Tensor(const at::Tensor&)>& avp,
                              const at::Tensor& b, int iters, double residual_tol = 1e-10);
/// the same, also returning CG's residual r = b - A x (as updated by the iteration)
at::Tensor conjugate_gradient(const std::function<at::Tensor(const at::Tensor&)>& avp,
                              const at::Tensor& b, int iters, double residual_tol,
                              at::Tensor* residual);

struct LineSearchResult {
  bool accepted = false;     // false: the returned params are x0
  at::Tensor params;         // the accepted (or original) flat parameters
  double step_fraction = 0;  // 0.5^k of the accepted step, 0 when rejected
  int evaluations = 0;       // how many candidate steps were evaluated
  double loss = 0;           // loss at the returned params
};

/// backtracking line search (spec §3.2): for f = 0.5^k, k = 0..max_backtracks-1 evaluate
/// loss(x0 + f fullstep); accept the first with (loss0 - loss_new) / (f expected_improve) >
/// accept_ratio. expected_improve = -grad . fullstep. loss_at may change the model's parameters.
LineSearchResult line_search(const std::function<double(const at::Tensor&)>& loss_at,
                             const at::Tensor& x0, const at::Tensor& fullstep,
                             double expected_improve, double loss0, int max_backtracks = 10,
                             double accept_ratio = 0.1);

/// The analytic Fisher-vector product of a free-std Gaussian policy on a fixed batch (spec §3.2):
///   F v = (1/N) J^T M J v + S(v) + damping v
/// J = Jacobian of the N*d_a means w.r.t. the flat parameters (log-std columns zero),
/// M = diag(1/sigma^2) repeated over rows, S(v) = 2 v on the log-std block (or, with the
/// reference bug, on the first N*d_a entries). The policy's parameters must not change while
/// this object is in use.
///
/// It caches the MLP's activations once and computes J v by forward-mode propagation and J^T u
/// by a hand-written backward pass (plain matmuls, no autograd). The reference's double-backward
/// trick (J v = d/dt <J^T t, v>) is the tests' oracle for it (tests/algorithms/rl_oracles.h).
class GaussianFisher {
 public:
  /// bug_rows: the N of the reference bug's slice length N * d_a (default: obs.size(0); pass the
  /// full batch size when obs is a subsample)
  GaussianFisher(nets::GaussianPolicyImpl& policy, const at::Tensor& obs, double damping,
                 bool damping_bug, int64_t bug_rows = -1);
  at::Tensor operator()(const at::Tensor& v) const;
  int64_t num_params() const { return num_params_; }
  /// J^T M J v summed over `chunks` contiguous row blocks (fixed order, so the result does not
  /// depend on `pool`), the blocks run as tasks of `pool` when given (TRPO's update threads).
  /// Default: one block, inline.
  void set_row_chunks(int chunks, TaskPool* pool = nullptr);

  // products with the Jacobian J of the [N, d_a] mean
  /// J v as [N, d_a] for a flat parameter vector v
  at::Tensor jvp_mean(const at::Tensor& v) const;
  /// J^T g as a flat parameter vector (log-std block 0) for g [N, d_a]
  at::Tensor vjp_mean(const at::Tensor& g_mean) const;
  /// the cached mean [N, d_a] at the parameters the object was built with
  const at::Tensor& mean() const { return mean_; }

 private:
  at::Tensor jtmjv(const at::Tensor& v) const;
  // J v on rows [begin, begin + len) -> [len, d_a]; J^T g for g of those rows -> flat vector
  at::Tensor jvp_rows(const at::Tensor& v, int64_t begin, int64_t len) const;
  at::Tensor vjp_rows(const at::Tensor& g_mean, int64_t begin, int64_t len) const;

  int chunks_ = 1;
  TaskPool* pool_ = nullptr;
  int64_t n_, act_dim_, num_params_, bug_rows_;
  double damping_;
  bool bug_;
  at::Tensor m_;  // [1, d_a] 1/sigma^2
  // layer weights, inputs of each layer h[0] = obs, ..., activation derivatives
  std::vector<at::Tensor> w_, h_, dact_;
  at::Tensor w_out_, mean_, dmu_;  // mean head weight [d_a, H], mu and 1 - mu^2 [N, d_a]
};

/// one-shot F v (builds a GaussianFisher; use the class for repeated products)
at::Tensor fisher_vector_product(nets::GaussianPolicyImpl& policy, const at::Tensor& obs,
                                 const at::Tensor& v, double damping, bool damping_bug);

/// the TRPO surrogate to minimise (spec §3.2):
/// -[mean(A exp(log_prob - old_log_prob)) + entropy_coef * entropy]
at::Tensor trpo_surrogate_loss(const at::Tensor& log_prob, const at::Tensor& old_log_prob,
                               const at::Tensor& advantages, const at::Tensor& entropy,
                               double entropy_coef);

/// mean over rows of KL(old || new) for diagonal Gaussians given [N, d_a] means and log-stds
at::Tensor gaussian_kl(const at::Tensor& old_mean, const at::Tensor& old_log_std,
                       const at::Tensor& new_mean, const at::Tensor& new_log_std);

// ---- the trainer ----

class Trpo final : public GaussianOnPolicyTrainer {
 public:
  Trpo(int obs_dim, int act_dim, const TrpoConfig& config = {});
  ~Trpo() override;

  std::string name() const override { return "trpo"; }
  int64_t batch_size() const override { return config_.batch_size; }
  /// the update of the file comment; the Fisher products, the surrogate's gradient and the value
  /// regression's gradients come from hand-written passes over cached MLP activations (same
  /// maths as autograd, several times faster; tests compare them with an autograd oracle)
  Metrics update_batch(const TransitionBatch& batch, const at::Tensor& rewards) override;
  TaskPool* update_pool() override { return pool_.get(); }
  double entropy_coef() const override { return config_.entropy_coef; }
  void save(torch::serialize::OutputArchive& archive) const override;
  void load(torch::serialize::InputArchive& archive) override;

  const TrpoConfig& config() const { return config_; }

 private:
  TrpoConfig config_;
  std::unique_ptr<TaskPool> pool_;  // config_.update_threads
};

/// registers the --trpo.* options bound to `config` (help texts and defaults beside the fields)
void add_options(CLI::App& app, TrpoConfig& config);

}  // namespace vild::algo
