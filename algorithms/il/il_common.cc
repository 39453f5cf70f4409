#include "algorithms/il/il_common.h"

#include <CLI/CLI.hpp>

#include <ATen/Functions.h>
#include <torch/autograd.h>
#include <torch/optim/optimizer.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "algorithms/rl/rl_util.h"
#include "vild/demonstrations.h"
#include "vild/error.h"
#include "vild/json_io.h"
#include "vild/stats.h"
#include "vild/task_pool.h"

namespace vild::algo {

DemoTensors make_demo_tensors(const Demonstrations& demos) {
  VILD_CHECK(demos.rows() > 0, "imitation: the demonstration set is empty; pass files with --demos");
  DemoTensors t;
  const int64_t n = demos.rows();
  t.states = at::from_blob(const_cast<float*>(demos.states().data()), {n, demos.obs_dim()},
                           at::kFloat).clone();
  t.actions = at::from_blob(const_cast<float*>(demos.actions().data()), {n, demos.act_dim()},
                            at::kFloat).clone();
  t.ids = at::from_blob(const_cast<int64_t*>(demos.demonstrator_ids().data()), {n}, at::kLong).clone();
  t.num_demonstrators = demos.num_demonstrators();
  t.demonstrator_rows = demos.row_index_lists();
  for (const auto& d : demos.demonstrators()) {
    const double level = d.provenance.noise_level;
    t.true_cov.push_back(std::isfinite(level) ? level * level
                                              : std::numeric_limits<double>::quiet_NaN());
    t.noise_models.push_back(d.provenance.noise_model);
  }
  return t;
}

at::Tensor uniform_index(int64_t n, int64_t b, at::Generator& gen) {
  VILD_CHECK(n > 0, "index sampler: no rows to sample from");
  return at::randperm(n, gen, at::TensorOptions().dtype(at::kLong)).narrow(0, 0, std::min(n, b));
}

at::Tensor reward_from_output(const at::Tensor& x, RewardOutput kind) {
  switch (kind) {
    case RewardOutput::kLinear: return x;
    case RewardOutput::kSoftplus: return at::softplus(x);          // -log sigmoid(-f)
    case RewardOutput::kLogSigmoidNeg: return -at::softplus(x);    // log sigmoid(-f)
  }
  return x;
}

at::Tensor bce_logits(const at::Tensor& f, double label, const at::Tensor& weight) {
  // BCEWithLogits(f, y) = softplus(f) - y f  (numerically stable)
  at::Tensor l = at::softplus(f) - label * f;
  if (weight.defined()) l = l * weight;
  return l.mean();
}

GpMode parse_gp_mode(const std::string& s) {
  if (s == "mix") return GpMode::kMix;
  if (s == "real") return GpMode::kReal;
  if (s == "fake") return GpMode::kFake;
  throw Error("gradient penalty mode: got '" + s + "', expected mix, real or fake");
}

std::string to_string(GpMode m) {
  return m == GpMode::kMix ? "mix" : m == GpMode::kReal ? "real" : "fake";
}

at::Tensor gradient_penalty_rows(const at::Tensor& x_real, const at::Tensor& x_fake, GpMode mode,
                                 double lambda, at::Generator& gen) {
  if (lambda == 0.0) return {};
  at::Tensor real = x_real.detach(), fake = x_fake.detach();
  const int64_t nr = real.size(0), nf = fake.size(0);
  if (nr > nf) real = real.index_select(0, uniform_index(nr, nf, gen));
  if (nf > nr) fake = fake.index_select(0, uniform_index(nf, nr, gen));
  if (mode == GpMode::kMix) {
    const at::Tensor alpha = at::rand({real.size(0), 1}, gen, real.options());
    return alpha * real + (1 - alpha) * fake;
  }
  return mode == GpMode::kReal ? real : fake;
}

at::Tensor gradient_penalty_at(const std::function<at::Tensor(const at::Tensor&)>& d,
                               const at::Tensor& rows, double lambda, double center) {
  if (lambda == 0.0 || !rows.defined()) return at::zeros({}, at::TensorOptions().dtype(at::kFloat));
  const at::Tensor xh = rows.detach().requires_grad_(true);
  const at::Tensor out = d(xh);
  const at::Tensor grad = torch::autograd::grad({out.sum()}, {xh}, {}, /*retain_graph=*/true,
                                                /*create_graph=*/true)[0];
  return lambda * (grad.norm(2, {1}) - center).pow(2).mean();
}

at::Tensor gradient_penalty(const std::function<at::Tensor(const at::Tensor&)>& d,
                            const at::Tensor& x_real, const at::Tensor& x_fake, GpMode mode,
                            double lambda, double center, at::Generator& gen) {
  return gradient_penalty_at(d, gradient_penalty_rows(x_real, x_fake, mode, lambda, gen), lambda,
                             center);
}

PenalisedStep penalised_step(torch::optim::Optimizer& optim, const std::function<at::Tensor()>& loss_fn,
                             const std::function<at::Tensor()>& penalty_fn, TaskPool* pool) {
  std::vector<at::Tensor> params;
  for (const auto& group : optim.param_groups())
    for (const auto& p : group.params()) params.push_back(p);
  PenalisedStep out;
  std::vector<at::Tensor> g_loss, g_pen;
  // the gradients of one function of the parameters; unused parameters get undefined ones
  auto grads_of = [&params](const at::Tensor& value) {
    if (!value.requires_grad()) return std::vector<at::Tensor>(params.size());
    return torch::autograd::grad({value}, params, {}, /*retain_graph=*/false,
                                 /*create_graph=*/false, /*allow_unused=*/true);
  };
  auto penalty_task = [&] {
    const at::Tensor pen = penalty_fn();
    g_pen = grads_of(pen);
    out.penalty = pen.detach();
  };
  TaskPool::Handle task;
  // ahead of other queued work (SAC's prepared passes): this thread waits for it next
  if (pool != nullptr && pool->threads() > 1) task = pool->submit_first(penalty_task);
  try {
    const at::Tensor loss = loss_fn();
    g_loss = grads_of(loss);
    out.loss = loss.detach();
  } catch (...) {
    if (task) pool->cancel(task);  // the task reads this frame: it must end before we leave
    throw;
  }
  if (task)
    pool->wait(task);
  else
    penalty_task();
  for (size_t i = 0; i < params.size(); ++i) {
    const at::Tensor& a = g_loss[i];
    const at::Tensor& b = g_pen[i];
    // (a parameter neither uses gets a zero gradient, as zero_grad() then backward() gave it)
    params[i].mutable_grad() = a.defined() && b.defined() ? a + b
                               : a.defined()              ? a
                               : b.defined()              ? b
                                                          : at::zeros_like(params[i]);
  }
  step_optimizer(optim);
  return out;
}

PenalisedStep gradient_penalised_step(torch::optim::Optimizer& optim,
                                      const std::function<at::Tensor()>& loss_fn,
                                      const std::function<at::Tensor(const at::Tensor&)>& d,
                                      const at::Tensor& x_real, const at::Tensor& x_fake, GpMode mode,
                                      double lambda, double center, at::Generator& gen,
                                      TaskPool* pool) {
  const at::Tensor xh = gradient_penalty_rows(x_real, x_fake, mode, lambda, gen);  // every draw
  return penalised_step(
      optim, loss_fn, [&d, &xh, lambda, center] { return gradient_penalty_at(d, xh, lambda, center); },
      pool);
}

ResolvedIlCommon resolve_il_common(const IlCommonConfig& c, const std::string& algo,
                                   const std::string& env_id) {
  VILD_CHECK(algo == "trpo" || algo == "ppo" || algo == "sac", "imitation: unknown RL trainer '",
             algo, "', expected trpo, ppo or sac");
  ResolvedIlCommon r;
  r.hidden = c.hidden.empty() ? std::vector<int64_t>{100, 100} : c.hidden;
  r.activation = c.activation.empty()
                     ? (algo == "trpo" ? nets::Activation::kTanh : nets::Activation::kRelu)
                     : nets::parse_activation(c.activation);
  r.lr = c.lr;
  r.gp_lambda = c.gp_lambda >= 0 ? c.gp_lambda : (algo == "ppo" ? 0.0 : 10.0);
  r.gp_mode = c.gp_mode;
  r.gp_center = c.gp_center;
  VILD_CHECK(c.batch_size > 0, "imitation: batch size must be positive, got ", c.batch_size);
  r.batch_size = c.batch_size;
  VILD_CHECK(c.d_step > 0, "imitation: d_step must be positive, got ", c.d_step);
  r.d_step = c.d_step;
  r.bce_negative = c.bce_negative >= 0 ? c.bce_negative != 0
                                       : env_id.rfind("LunarLander", 0) == 0;
  r.seed = c.seed;
  return r;
}

std::vector<std::string> cov_columns(int64_t num_demonstrators) {
  if (num_demonstrators > kMaxCovColumns) return {"cov_min", "cov_mean", "cov_max"};
  std::vector<std::string> cols;
  for (int64_t k = 0; k < num_demonstrators; ++k) cols.push_back(fmt::format("cov_k{}", k));
  return cols;
}

std::vector<double> cov_column_values(const std::vector<double>& c) {
  if (static_cast<int64_t>(c.size()) <= kMaxCovColumns) return c;
  double s = 0;
  for (double x : c) s += x;
  return {*std::min_element(c.begin(), c.end()), s / static_cast<double>(c.size()),
          *std::max_element(c.begin(), c.end())};
}

void set_cov_summary(Json& o, const std::vector<double>& est, const std::vector<double>& truth) {
  Json e = Json::array(), t = Json::array();
  for (double x : est) e.push_back(x);
  for (double x : truth) t.push_back(std::isfinite(x) ? Json(x) : Json());
  o["cov_estimate"] = e;
  o["cov_true"] = t;
  const double rho = spearman(est, truth);
  o["cov_spearman"] = std::isfinite(rho) ? Json(rho) : Json();
}

std::string cov_report(const std::string& who, const std::vector<double>& est, const DemoTensors& demos) {
  std::string s = who + " estimated covariance C_omega(k) (mean over action dims) vs the true sigma_k^2:\n";
  s += fmt::format("  {:>4}  {:>12}  {:>12}  {}\n", "k", "estimate", "true", "noise");
  for (int64_t k = 0; k < demos.num_demonstrators && k < kMaxCovColumns; ++k) {
    const double t = demos.true_cov[static_cast<size_t>(k)];
    s += fmt::format("  {:>4}  {:>12.5f}  {:>12}  {}\n", k, est[static_cast<size_t>(k)],
                     std::isfinite(t) ? fmt::format("{:.5f}", t) : std::string("unknown"),
                     demos.noise_models[static_cast<size_t>(k)]);
  }
  const double rho = spearman(est, demos.true_cov);
  s += std::isfinite(rho) ? fmt::format("  Spearman rank correlation: {:.3f}\n", rho)
                          : std::string("  Spearman rank correlation: n/a (true noise unknown)\n");
  return s;
}

void add_options(CLI::App& app, IlCommonConfig& c) {
  app.add_option("--il.hidden", c.hidden, "Reward/posterior widths (default: the RL trainer's, 100 100)");
  app.add_option("--il.activation", c.activation, "tanh or relu (default: the RL trainer's)");
  app.add_option("--il.lr", c.lr, "Discriminator / noise-model learning rate")->capture_default_str();
  app.add_option("--il.gp-lambda", c.gp_lambda, "Gradient penalty weight (-1: 10, 0 under PPO)")
      ->capture_default_str();
  app.add_option_function<std::string>(
         "--il.gp-mode", [&c](const std::string& v) { c.gp_mode = parse_gp_mode(v); },
         "Gradient penalty interpolation: mix, real or fake")
      ->check(CLI::IsMember({"mix", "real", "fake"}))
      ->default_str("mix");
  app.add_option("--il.gp-center", c.gp_center, "Gradient penalty target norm")->capture_default_str();
  app.add_option("--il.batch-size", c.batch_size, "Demonstration rows per update")->capture_default_str();
  app.add_option("--il.d-step", c.d_step, "Reward updates per on-policy RL update")->capture_default_str();
  app.add_option("--il.bce-negative", c.bce_negative,
                 "-1 auto (LunarLander: 1); 1: real label 0 and reward log sigmoid(-f) < 0")
      ->capture_default_str();
}

}  // namespace vild::algo
