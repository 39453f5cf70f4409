#include "algorithms/rl/trpo.h"

#include <CLI/CLI.hpp>
#include "algorithms/options.h"

#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Functions.h>
#include <ATen/TensorOperators.h>
#include <c10/core/GradMode.h>
#include <torch/optim/adam.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

#include "algorithms/rl/rl_util.h"
#include "nets/gaussian.h"
#include "nets/gemm.h"
#include "nets/module_utils.h"
#include "vild/error.h"

namespace vild::algo {

void TrpoConfig::validate() const {
  VILD_CHECK(gamma > 0 && gamma <= 1, "trpo.gamma must be in (0, 1], got ", gamma);
  VILD_CHECK(lambda >= 0 && lambda <= 1, "trpo.lambda must be in [0, 1], got ", lambda);
  VILD_CHECK(value_lr > 0, "trpo.value_lr must be > 0, got ", value_lr);
  VILD_CHECK(value_epochs >= 0, "trpo.value_epochs must be >= 0, got ", value_epochs);
  VILD_CHECK(value_minibatch >= 1, "trpo.value_minibatch must be >= 1, got ", value_minibatch);
  VILD_CHECK(cg_iters >= 1, "trpo.cg_iters must be >= 1, got ", cg_iters);
  VILD_CHECK(damping >= 0, "trpo.damping must be >= 0, got ", damping);
  VILD_CHECK(max_kl > 0, "trpo.max_kl must be > 0, got ", max_kl);
  VILD_CHECK(max_backtracks >= 1, "trpo.max_backtracks must be >= 1, got ", max_backtracks);
  VILD_CHECK(batch_size >= 1, "trpo.batch_size must be >= 1, got ", batch_size);
  VILD_CHECK(fisher_stride >= 1, "trpo.fisher_stride must be >= 1, got ", fisher_stride);
  VILD_CHECK(update_threads >= 1, "trpo.update_threads must be >= 1, got ", update_threads);
  VILD_CHECK(!hidden.empty(), "trpo.hidden must list at least one width (e.g. 100,100)");
}

// ---- conjugate gradient and line search (spec §3.2) ----

at::Tensor conjugate_gradient(const std::function<at::Tensor(const at::Tensor&)>& avp,
                              const at::Tensor& b, int iters, double residual_tol) {
  return conjugate_gradient(avp, b, iters, residual_tol, nullptr);
}

at::Tensor conjugate_gradient(const std::function<at::Tensor(const at::Tensor&)>& avp,
                              const at::Tensor& b, int iters, double residual_tol,
                              at::Tensor* residual) {
  c10::NoGradGuard no_grad;
  at::Tensor x = at::zeros_like(b);
  at::Tensor r = b.clone();
  at::Tensor p = b.clone();
  double rdotr = r.dot(r).item<double>();
  if (rdotr >= residual_tol) {  // else b ~ 0: x = 0 (avoids 0/0)
    for (int i = 0; i < iters; ++i) {
      at::Tensor ap = avp(p);
      const double alpha = rdotr / p.dot(ap).item<double>();
      x.add_(p, alpha);
      r.add_(ap, -alpha);
      const double new_rdotr = r.dot(r).item<double>();
      p = r + (new_rdotr / rdotr) * p;
      rdotr = new_rdotr;
      if (rdotr < residual_tol) break;
    }
  }
  if (residual) *residual = r;
  return x;
}

LineSearchResult line_search(const std::function<double(const at::Tensor&)>& loss_at,
                             const at::Tensor& x0, const at::Tensor& fullstep,
                             double expected_improve, double loss0, int max_backtracks,
                             double accept_ratio) {
  LineSearchResult out;
  double frac = 1.0;
  for (int k = 0; k < max_backtracks; ++k, frac *= 0.5) {
    at::Tensor x = x0 + frac * fullstep;
    const double loss = loss_at(x);
    ++out.evaluations;
    const double ratio = (loss0 - loss) / (expected_improve * frac);
    if (ratio > accept_ratio) {
      out.accepted = true;
      out.params = x;
      out.step_fraction = frac;
      out.loss = loss;
      return out;
    }
  }
  out.params = x0;
  out.loss = loss0;
  return out;
}

// ---- Fisher-vector product ----

GaussianFisher::GaussianFisher(nets::GaussianPolicyImpl& policy, const at::Tensor& obs,
                               double damping, bool damping_bug, int64_t bug_rows)
    : damping_(damping), bug_(damping_bug) {
  VILD_CHECK(policy.std_mode() == nets::StdMode::kFree,
             "GaussianFisher: the analytic Fisher needs the free log-std policy (StdMode::kFree)");
  act_dim_ = policy.act_dim();
  n_ = obs.size(0);
  bug_rows_ = bug_rows >= 0 ? bug_rows : n_;
  num_params_ = nets::num_parameters(policy);
  c10::NoGradGuard no_grad;
  // cache the forward pass: h[k] is the input of hidden layer k, dact[k] its activation's
  // derivative; the mean is tanh(h[L] W_out^T + b_out)
  at::Tensor h = obs.contiguous();
  for (const auto& layer : policy.hidden_layers()) {
    h_.push_back(h);
    w_.push_back(layer->weight);
    at::Tensor z = nets::addmm(layer->bias, h, layer->weight.t());
    if (policy.activation() == nets::Activation::kTanh) {
      h = nets::fast_tanh(z);
      dact_.push_back(1.0 - h.square());
    } else {
      h = at::relu(z);
      dact_.push_back((z > 0).to(z.scalar_type()));
    }
  }
  h_.push_back(h);
  w_out_ = policy.mean_head()->weight;
  mean_ = nets::fast_tanh(nets::addmm(policy.mean_head()->bias, h, w_out_.t()));
  dmu_ = 1.0 - mean_.square();
  m_ = at::exp(-2.0 * at::clamp(policy.log_std_parameter(), nets::kLogStdMin, nets::kLogStdMax));
}

at::Tensor GaussianFisher::jvp_mean(const at::Tensor& v) const { return jvp_rows(v, 0, n_); }

at::Tensor GaussianFisher::vjp_mean(const at::Tensor& g_mean) const {
  return vjp_rows(g_mean, 0, n_);
}

void GaussianFisher::set_row_chunks(int chunks, TaskPool* pool) {
  VILD_CHECK(chunks >= 1, "GaussianFisher::set_row_chunks: chunks must be >= 1, got ", chunks);
  chunks_ = chunks;
  pool_ = pool;
}

at::Tensor GaussianFisher::jvp_rows(const at::Tensor& v, int64_t begin, int64_t len) const {
  c10::NoGradGuard no_grad;
  const size_t layers = w_.size();
  // forward mode, layer by layer: dz_k = dh_{k-1} W_k^T + h_{k-1} dW_k^T + db_k
  int64_t off = act_dim_;
  at::Tensor dh;
  for (size_t k = 0; k <= layers; ++k) {
    const at::Tensor& w = k < layers ? w_[k] : w_out_;
    at::Tensor dw = v.narrow(0, off, w.numel()).view(w.sizes());
    off += w.numel();
    at::Tensor db = v.narrow(0, off, w.size(0));
    off += w.size(0);
    at::Tensor dz = nets::addmm(db, h_[k].narrow(0, begin, len), dw.t());
    if (dh.defined()) nets::gemm_out(dz, dh, w.t(), /*accumulate=*/true);
    dh = dz.mul_(k < layers ? dact_[k].narrow(0, begin, len) : dmu_.narrow(0, begin, len));
  }
  return dh;
}

at::Tensor GaussianFisher::vjp_rows(const at::Tensor& g_mean, int64_t begin, int64_t len) const {
  c10::NoGradGuard no_grad;
  const size_t layers = w_.size();
  at::Tensor out = at::empty({num_params_}, g_mean.options());
  out.narrow(0, 0, act_dim_).zero_();  // the mean does not depend on the log-std
  // offsets of each layer's (weight, bias) in the flat vector
  std::vector<int64_t> offsets(layers + 1);
  int64_t off = act_dim_;
  for (size_t k = 0; k <= layers; ++k) {
    offsets[k] = off;
    const at::Tensor& w = k < layers ? w_[k] : w_out_;
    off += w.numel() + w.size(0);
  }
  // backpropagation through the cached activations
  at::Tensor g = g_mean * dmu_.narrow(0, begin, len);
  for (size_t k = layers + 1; k-- > 0;) {
    const at::Tensor& w = k < layers ? w_[k] : w_out_;
    if (k < layers) g.mul_(dact_[k].narrow(0, begin, len));
    at::Tensor gw = out.narrow(0, offsets[k], w.numel()).view(w.sizes());
    at::Tensor gb = out.narrow(0, offsets[k] + w.numel(), w.size(0));
    nets::gemm_out(gw, g.t(), h_[k].narrow(0, begin, len));
    at::sum_out(gb, g, {0});
    if (k > 0) g = nets::mm(g, w);
  }
  return out;
}

at::Tensor GaussianFisher::jtmjv(const at::Tensor& v) const {
  // u = M J v / N, then J^T u, over row blocks
  const double n = static_cast<double>(n_);
  auto block = [&](int64_t begin, int64_t len) {
    return vjp_rows(jvp_rows(v, begin, len).mul_(m_).div_(n), begin, len);
  };
  const int64_t chunks = std::min<int64_t>(chunks_, n_);
  if (chunks <= 1) return block(0, n_);
  std::vector<at::Tensor> parts(chunks);
  std::vector<std::function<void()>> fns;
  fns.reserve(chunks);
  for (int64_t c = 0; c < chunks; ++c) {
    const int64_t begin = n_ * c / chunks, end = n_ * (c + 1) / chunks;
    fns.emplace_back([&, c, begin, end] { parts[c] = block(begin, end - begin); });
  }
  if (pool_ != nullptr) {
    pool_->run(fns);
  } else {
    for (auto& f : fns) f();
  }
  for (int64_t c = 1; c < chunks; ++c) parts[0].add_(parts[c]);
  return parts[0];
}

at::Tensor GaussianFisher::operator()(const at::Tensor& v) const {
  VILD_CHECK(v.dim() == 1 && v.numel() == num_params_, "GaussianFisher: v has shape ", v.sizes(),
             " but the policy has ", num_params_, " parameters");
  c10::NoGradGuard no_grad;
  at::Tensor out = jtmjv(v);
  // S(v): the log-std Fisher 2 v. The reference slices by the size of M (N * d_a), spec §10.2.
  const int64_t s_len = bug_ ? std::min(bug_rows_ * act_dim_, num_params_) : act_dim_;
  out.narrow(0, 0, s_len).add_(v.narrow(0, 0, s_len), 2.0);
  return out.add_(v, damping_);
}

at::Tensor fisher_vector_product(nets::GaussianPolicyImpl& policy, const at::Tensor& obs,
                                 const at::Tensor& v, double damping, bool damping_bug) {
  return GaussianFisher(policy, obs, damping, damping_bug)(v);
}

// ---- losses ----

at::Tensor trpo_surrogate_loss(const at::Tensor& log_prob, const at::Tensor& old_log_prob,
                               const at::Tensor& advantages, const at::Tensor& entropy,
                               double entropy_coef) {
  return -((advantages * at::exp(log_prob - old_log_prob)).mean() + entropy_coef * entropy);
}

at::Tensor gaussian_kl(const at::Tensor& old_mean, const at::Tensor& old_log_std,
                       const at::Tensor& new_mean, const at::Tensor& new_log_std) {
  at::Tensor var_old = at::exp(2.0 * old_log_std), var_new = at::exp(2.0 * new_log_std);
  at::Tensor kl = new_log_std - old_log_std +
                  (var_old + (old_mean - new_mean).square()) / (2.0 * var_new) - 0.5;
  return kl.sum(-1).mean();
}

// ---- the trainer ----

namespace {
// the Fisher products' row blocks: always two, so one and two update threads compute the same sums
constexpr int kFisherChunks = 2;

const TrpoConfig& validated(const TrpoConfig& c) {
  c.validate();
  return c;
}
}  // namespace

// spec §3.2: only the value net has an optimiser
Trpo::Trpo(int obs_dim, int act_dim, const TrpoConfig& config)
    : GaussianOnPolicyTrainer(obs_dim, act_dim, validated(config).hidden, config.activation,
                              config.log_std_init, config.value_lr, config.seed),
      config_(config),
      pool_(std::make_unique<TaskPool>(config.update_threads)) {}

Trpo::~Trpo() = default;

Metrics Trpo::update_batch(const TransitionBatch& batch, const at::Tensor& rewards) {
  const at::Tensor obs = batch.obs.contiguous();
  const at::Tensor act = batch.act.contiguous();
  const int64_t n = obs.size(0);

  using Clock = std::chrono::steady_clock;
  auto ms_since = [](Clock::time_point t) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
  };
  const auto t_start = Clock::now();
  // (a) V(s) of the batch under the current value net -> GAE (spec §3.1)
  GaeResult gae = on_policy_advantages(*value_, batch, check_rewards(rewards, n, "Trpo::update"),
                                       config_.gamma, config_.lambda, config_.bootstrap_truncated);

  const double gae_ms = ms_since(t_start);
  // (b) value regression first: epochs of shuffled minibatches (spec §3.2). It reads the value
  // net and the returns of (a) only and (c) never touches the value net, so with update threads
  // it runs beside (c); on one thread it runs at the wait below (same results either way).
  double value_loss = 0.0, value_ms = 0.0;
  TaskPool::Handle value_task = pool_->submit([&] {
    const auto t_value = Clock::now();
    value_loss = fit_value(*value_, *value_optim_, obs, gae.returns, config_.value_epochs,
                           config_.value_minibatch, gen_);
    value_ms = ms_since(t_value);
  });
  // the task reads this frame: if the policy step throws, drop the value fit when it has not
  // started, else wait for it (the normal path waits below and rethrows its error)
  struct CancelOnExit {
    TaskPool& pool;
    const TaskPool::Handle& task;
    ~CancelOnExit() { pool.cancel(task); }
  } cancel_on_exit{*pool_, value_task};

  const auto t_policy = Clock::now();
  // (c) policy step with the advantages from (a)
  const at::Tensor adv = gae.advantages;
  GaussianFisher fisher(*policy_, obs, config_.damping, config_.fisher_damping_bug);
  fisher.set_row_chunks(kFisherChunks, pool_.get());
  nets::GaussianParams old;
  at::Tensor old_lp, loss_grad;
  double loss0 = 0.0;
  {
    // gradient of L at theta_old, where rho = 1: dL/dlogpi_i = -A_i / N, and
    // dlogpi/dmu = (a - mu) / sigma^2, dlogpi/dlogsigma = z^2 - 1 (z = (a - mu) / sigma)
    c10::NoGradGuard no_grad;
    const at::Tensor& ls_param = policy_->log_std_parameter();
    const at::Tensor log_std = at::clamp(ls_param, nets::kLogStdMin, nets::kLogStdMax);
    old.mean = fisher.mean();
    old.log_std = log_std.expand_as(old.mean);
    const at::Tensor inv_std = at::exp(-log_std);
    const at::Tensor z = (act - old.mean) * inv_std;
    old_lp = nets::gaussian_log_prob_from_noise(z, old.log_std);
    const at::Tensor dl_dlp = (adv * (-1.0 / static_cast<double>(n))).unsqueeze(1);
    loss_grad = fisher.vjp_mean(dl_dlp * z * inv_std);
    // log-std block: surrogate term plus the entropy's d/dlogsigma = 1 (zero where clamped)
    at::Tensor g_ls = (dl_dlp * (z.square() - 1.0)).sum(0) - config_.entropy_coef;
    g_ls = g_ls * ((ls_param >= nets::kLogStdMin) & (ls_param <= nets::kLogStdMax)).squeeze(0);
    loss_grad.narrow(0, 0, policy_->act_dim()).copy_(g_ls);
    loss0 = trpo_surrogate_loss(old_lp, old_lp, adv, policy_->entropy(), config_.entropy_coef)
                .item<double>();
  }

  const double grad_ms = ms_since(t_policy);
  const auto t_cg = Clock::now();
  // Fisher products on the whole batch (reference) or on every fisher_stride-th row
  std::unique_ptr<GaussianFisher> sub_fisher;
  if (config_.fisher_stride > 1) {
    sub_fisher =
        std::make_unique<GaussianFisher>(*policy_, obs.slice(0, 0, n, config_.fisher_stride),
                                         config_.damping, config_.fisher_damping_bug, n);
    sub_fisher->set_row_chunks(kFisherChunks, pool_.get());
  }
  const GaussianFisher& fvp = sub_fisher ? *sub_fisher : fisher;
  const at::Tensor neg_grad = -loss_grad;
  at::Tensor residual;
  at::Tensor stepdir = conjugate_gradient([&](const at::Tensor& v) { return fvp(v); }, neg_grad,
                                          config_.cg_iters, config_.cg_residual_tol, &residual);
  // shs = 1/2 x^T F x; F x = b - r for CG's solution x and residual r
  const double shs =
      0.5 * (config_.shs_from_cg ? stepdir.dot(neg_grad - residual) : stepdir.dot(fvp(stepdir)))
                .item<double>();
  // a vanishing or non-finite step (e.g. all advantages equal) leaves the policy unchanged
  const bool usable = std::isfinite(shs) && shs > 0;
  const double beta = usable ? std::sqrt(config_.max_kl / shs) : 0.0;
  const at::Tensor fullstep = stepdir * beta;
  const double expected = -loss_grad.dot(fullstep).item<double>();

  const double cg_ms = ms_since(t_cg);
  const auto t_ls = Clock::now();
  const at::Tensor x0 = nets::flat_parameters(*policy_);
  // the distribution at the last evaluated parameters (the accepted ones when the search
  // succeeds: its last evaluation is the accepted step), reused for the KL below
  nets::GaussianParams last;
  auto loss_at = [&](const at::Tensor& x) {
    c10::NoGradGuard no_grad;
    nets::set_flat_parameters(*policy_, x);
    last = policy_->forward(obs);
    return trpo_surrogate_loss(nets::gaussian_log_prob(act, last.mean, last.log_std), old_lp, adv,
                               policy_->entropy(), config_.entropy_coef)
        .item<double>();
  };
  LineSearchResult ls;
  if (usable) {
    ls = line_search(loss_at, x0, fullstep, expected, loss0, config_.max_backtracks,
                     config_.accept_ratio);
  } else {
    ls.params = x0;
    ls.loss = loss0;
  }
  nets::set_flat_parameters(*policy_, ls.params);
  ++updates_;
  const double ls_ms = ms_since(t_ls);
  pool_->wait(value_task);

  double kl = 0.0, entropy = 0.0;
  {
    c10::NoGradGuard no_grad;
    // a rejected (or skipped) step restores theta_old: KL 0
    if (ls.accepted) {
      kl = gaussian_kl(old.mean, old.log_std, last.mean, last.log_std).item<double>();
    }
    entropy = policy_->entropy().item<double>();
  }
  return {{"loss/value", value_loss},
          {"loss/policy", loss0},
          {"loss/policy_after", ls.loss},
          {"trpo/kl", kl},
          {"trpo/step_fraction", ls.step_fraction},
          {"trpo/accepted", ls.accepted ? 1.0 : 0.0},
          {"trpo/expected_improve", expected},
          {"policy/entropy", entropy},
          {"policy/batch_rows", static_cast<double>(n)},
          {"time/gae_ms", gae_ms},
          {"time/value_fit_ms", value_ms},
          {"time/policy_grad_ms", grad_ms},
          {"time/cg_ms", cg_ms},
          {"time/line_search_ms", ls_ms},
          {"time/update_ms", ms_since(t_start)}};
}

void Trpo::save(torch::serialize::OutputArchive& archive) const { save_common(archive); }

void Trpo::load(torch::serialize::InputArchive& archive) { load_common(archive); }

void add_options(CLI::App& app, TrpoConfig& c) {
  app.add_option("--trpo.hidden", c.hidden, "Hidden widths")->capture_default_str();
  add_activation_option(app, "--trpo.activation", c.activation);
  app.add_option("--trpo.gamma", c.gamma, "Discount")->capture_default_str();
  app.add_option("--trpo.lambda", c.lambda, "GAE lambda")->capture_default_str();
  app.add_option("--trpo.max-kl", c.max_kl, "Trust region")->capture_default_str();
  app.add_option("--trpo.damping", c.damping, "Fisher damping")->capture_default_str();
  app.add_option("--trpo.cg-iters", c.cg_iters, "Conjugate-gradient iterations")->capture_default_str();
  app.add_option("--trpo.entropy-coef", c.entropy_coef, "Entropy bonus")->capture_default_str();
  app.add_option("--trpo.value-lr", c.value_lr, "Value learning rate")->capture_default_str();
  app.add_option("--trpo.value-epochs", c.value_epochs,
                 "Value regression epochs per update (reference 3)")->capture_default_str();
  app.add_option("--trpo.value-minibatch", c.value_minibatch, "Value regression minibatch rows")
      ->capture_default_str();
  app.add_option("--trpo.log-std-init", c.log_std_init, "Initial log-std")->capture_default_str();
  app.add_option("--trpo.batch-size", c.batch_size, "Minimum rows per update")->capture_default_str();
  app.add_option("--trpo.fisher-damping-bug", c.fisher_damping_bug,
                 "true: the reference's Fisher damping on N*d_a entries (reference_spec 10); "
                 "false: the corrected form")
      ->capture_default_str();
}

}  // namespace vild::algo
