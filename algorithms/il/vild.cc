#include "algorithms/il/vild.h"

#include <CLI/CLI.hpp>

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "algorithms/rl/rl_util.h"
#include "nets/gaussian.h"
#include "nets/module_utils.h"
#include "vild/error.h"
#include "vild/seeding.h"
#include "vild/json_io.h"
#include "vild/logger.h"
#include "vild/rl_trainer.h"
#include "vild/stats.h"

namespace vild::algo {

namespace {

bool starts_with(const std::string& s, const char* p) { return s.rfind(p, 0) == 0; }
}  // namespace

VildIs parse_vild_is(const std::string& s) {
  if (s == "none") return VildIs::kNone;
  if (s == "full") return VildIs::kFull;
  if (s == "truncated") return VildIs::kTruncated;
  if (s == "sampling-only") return VildIs::kSamplingOnly;
  throw Error("VILD importance sampling: got '" + s +
              "', expected none (per_alpha 0), full (1), truncated (2, the paper's VILD (IS)) or "
              "sampling-only (3)");
}

std::string to_string(VildIs is) {
  switch (is) {
    case VildIs::kNone: return "none";
    case VildIs::kFull: return "full";
    case VildIs::kTruncated: return "truncated";
    case VildIs::kSamplingOnly: return "sampling-only";
  }
  return "?";
}

// ---- losses (spec §5.3-5.6) ----

at::Tensor vild_psi_loss(const at::Tensor& reward_rows, const at::Tensor& log_q,
                         const at::Tensor& data_term, const at::Tensor& cov_rows,
                         const at::Tensor& mean, const at::Tensor& log_std, double entropy_weight,
                         double psi_coef, double penalty, bool min_cov_scale) {
  // Eq. 13 per time step: E_q[r(s, a~)] + H(q) - E_q[-log p_omega(u | a~, k)] (the entropy is
  // estimated by -mean log q and weighted, the error term is averaged over rows and dims)
  const double d = static_cast<double>(data_term.size(1));
  const at::Tensor e = data_term.mean();
  const at::Tensor r = reward_rows.mean() - entropy_weight * log_q.mean();
  at::Tensor loss = -(r / d / psi_coef - e);
  if (min_cov_scale) loss = loss * cov_rows.min().detach();
  if (penalty != 0.0) loss = loss + penalty * (mean.pow(2).mean() + log_std.pow(2).mean());
  return loss;
}

at::Tensor vild_omega_loss(const at::Tensor& data_term, const at::Tensor& log_norm,
                           const at::Tensor& cov, double noise_t) {
  // -E_q[log p_omega(u | a~, k)] (data term + log-normaliser), minus the trace term
  // T/2 E Tr(C^-1 Sigma_k) with Sigma_k = noise_t^2 I (Eq. 13), all averaged over rows and dims
  at::Tensor loss = data_term.mean() + log_norm.mean();
  if (noise_t != 0.0) loss = loss - 0.5 * noise_t * noise_t * cov.reciprocal().mean();
  return loss;
}

at::Tensor vild_linear_reward_loss(const at::Tensor& x_real, const at::Tensor& x_fake,
                                   const at::Tensor& weight) {
  // Eq. 13's reward terms: maximise E_q[r(s, a~)] (importance-weighted, Eq. 14) minus the
  // log-partition estimated on the agent's samples (the ME-IRL form, paper §3.5)
  const at::Tensor real = weight.defined() ? (weight * x_real).mean() : x_real.mean();
  return -(real - x_fake.mean());
}

at::Tensor vild_bce_reward_loss(const at::Tensor& f_real, const at::Tensor& f_fake,
                                const at::Tensor& weight, bool bce_negative) {
  const double real_label = bce_negative ? 0.0 : 1.0;
  return bce_logits(f_real, real_label, weight) + bce_logits(f_fake, 1.0 - real_label);
}

IsDistribution vild_is_distribution(const at::Tensor& geo_mean_cov, VildIs mode) {
  return vild_is_distribution_from_score(geo_mean_cov.to(at::kDouble).reciprocal(), mode);
}

IsDistribution vild_is_distribution_from_score(const at::Tensor& score, VildIs mode) {
  // Eq. 14: sample demonstrators in proportion to their precision; weights nu(k) / p(k) with
  // nu(k) = 1/K (the reference's assumption, spec §10.3)
  IsDistribution d;
  const at::Tensor inv = score.to(at::kDouble);
  d.probs = inv / inv.sum();
  const double k = static_cast<double>(score.size(0));
  switch (mode) {
    case VildIs::kFull: d.weights = (k * d.probs).reciprocal(); break;
    case VildIs::kTruncated: d.weights = at::clamp_max((k * d.probs).reciprocal(), 1.0); break;
    case VildIs::kNone:
    case VildIs::kSamplingOnly: d.weights = at::ones_like(d.probs); break;
  }
  d.probs = d.probs.to(at::kFloat);
  d.weights = d.weights.to(at::kFloat);
  return d;
}

at::Tensor vild_is_draw(const std::vector<std::vector<int64_t>>& demonstrator_rows, const at::Tensor& probs,
                        int64_t b, bool reference_draw, at::Generator& gen, at::Tensor* ks_out) {
  const int64_t k_count = static_cast<int64_t>(demonstrator_rows.size());
  VILD_CHECK(probs.numel() == k_count, "IS draw: ", probs.numel(), " probabilities for ", k_count,
             " demonstrators");
  const at::Tensor ks = at::multinomial(probs.to(at::kDouble), b, /*replacement=*/true, gen);
  const at::Tensor pos = at::rand({b}, gen, at::TensorOptions().dtype(at::kDouble));
  const int64_t* kp = ks.data_ptr<int64_t>();
  const double* up = pos.data_ptr<double>();
  std::vector<std::vector<int64_t>> pools(static_cast<size_t>(k_count));
  std::vector<char> filled(static_cast<size_t>(k_count), 0);
  at::Tensor out = at::empty({b}, at::kLong);
  int64_t* op = out.data_ptr<int64_t>();
  for (int64_t j = 0; j < b; ++j) {
    const auto k = static_cast<size_t>(kp[j]);
    auto& pool = pools[k];
    if (!filled[k] || pool.empty()) {  // (an exhausted pool starts again)
      pool = demonstrator_rows[k];
      filled[k] = 1;
      VILD_CHECK(!pool.empty(), "IS draw: demonstrator ", k, " has no rows");
    }
    const auto n = static_cast<int64_t>(pool.size());
    const int64_t i = std::min(n - 1, static_cast<int64_t>(up[j] * static_cast<double>(n)));
    op[j] = reference_draw ? i + pool.front() : pool[static_cast<size_t>(i)];
    pool.erase(pool.begin() + i);
  }
  if (ks_out) *ks_out = ks;
  return out;
}

// ---- the learner ----

Vild::Vild(DemoTensors demos, const VildConfig& config, const IlCommonConfig& common,
           const std::string& algo, const std::string& env_id, int64_t max_steps)
    : demos_(std::move(demos)),
      config_(config),
      common_(resolve_il_common(common, algo, env_id)),
      algo_(algo),
      max_steps_(max_steps),
      is_(parse_vild_is(config.is)),
      gen_(at::make_generator<at::CPUGeneratorImpl>(common.seed)),
      perturb_gen_(
          at::make_generator<at::CPUGeneratorImpl>(derive_seed(common.seed, "vild_perturb"))),
      reward_fn_([this](const TransitionBatch& b) { return reward(b.obs, b.act); }) {
  const bool on_policy = algo != "sac";
  std::string kind = config.reward;
  if (kind == "auto")
    kind = starts_with(env_id, "Pendulum") || starts_with(env_id, "LunarLander") ? "logsigmoid"
                                                                                : "linear";
  VILD_CHECK(kind == "linear" || kind == "logsigmoid", "VILD reward: got '", config.reward,
             "', expected auto, linear or logsigmoid");
  output_ = kind == "linear" ? RewardOutput::kLinear
                             : (common_.bce_negative ? RewardOutput::kLogSigmoidNeg
                                                     : RewardOutput::kSoftplus);
  q_step_ = config.q_step > 0 ? config.q_step : (on_policy ? 10 : 1);
  q_step_switch_ = config.q_step_until * static_cast<double>(max_steps);
  VILD_CHECK(config.is_distribution == "geo-mean" || config.is_distribution == "paper",
             "VILD is_distribution: got '", config.is_distribution,
             "', expected geo-mean (the reference's 1 / geometric-mean covariance) or paper "
             "(Eq. 14's ||vec C^-1||_1)");
  paper_is_ = config.is_distribution == "paper";
  VILD_CHECK(config.posterior == "tanh" || config.posterior == "gaussian", "VILD posterior: got '",
             config.posterior, "', expected tanh (the reference's squashed sample) or gaussian "
             "(the paper's Eq. 12)");
  gaussian_posterior_ = config.posterior == "gaussian";
  VILD_CHECK(config.bc_steps >= 0, "VILD: bc_steps must be >= 0, got ", config.bc_steps);
  VILD_CHECK(config.noise_t >= 0, "VILD: noise_t must be >= 0, got ", config.noise_t);
  std::string psi_std = config.psi_std;
  if (psi_std == "auto") psi_std = on_policy ? "free" : "state";
  VILD_CHECK(psi_std == "free" || psi_std == "state", "VILD psi_std: got '", config.psi_std,
             "', expected auto, free or state");
  const int64_t ds = demos_.obs_dim(), da = demos_.act_dim(), k = demos_.num_demonstrators;

  reward_net_ = nets::RewardNet(ds, da, common_.hidden, common_.activation,
                                output_ == RewardOutput::kLinear ? config.reward_clip : 0.0);
  noise_ = nets::DemonstratorNoise(da, k, nets::parse_noise_distribution(config.noise), config.omega_init);
  posterior_ = nets::Posterior(nets::PosteriorOptions(ds, da, k)
                                   .hidden(common_.hidden)
                                   .activation(common_.activation)
                                   .std_mode(psi_std == "free" ? nets::StdMode::kFree
                                                               : nets::StdMode::kStateDependent));
  reward_optim_ = std::make_unique<torch::optim::Adam>(reward_net_->parameters(),
                                                       torch::optim::AdamOptions(common_.lr));
  noise_optim_ = std::make_unique<torch::optim::Adam>(noise_->parameters(),
                                                      torch::optim::AdamOptions(common_.lr));
  psi_params_ = posterior_->parameters();
  psi_optim_ = std::make_unique<torch::optim::Adam>(psi_params_,
                                                    torch::optim::AdamOptions(config.psi_lr));
}

Vild::~Vild() = default;

int Vild::q_step_at(int64_t total_step) const {
  return static_cast<double>(total_step) > q_step_switch_ ? 1 : q_step_;
}

nets::PolicySample Vild::sample_posterior(const at::Tensor& s, const at::Tensor& u,
                                          const at::Tensor& k, bool antithetic) {
  if (!gaussian_posterior_) return posterior_->sample(s, u, k, antithetic, gen_);
  // Eq. 12: q_psi(a | s, u, k) = N(a | mu, sigma^2), sampled by reparameterisation, unsquashed
  const nets::GaussianParams p = posterior_->forward(s, u, k);
  const at::Tensor eps = at::randn(p.mean.sizes(), gen_, p.mean.options());
  const at::Tensor noise = at::exp(p.log_std) * eps;
  at::Tensor lp = nets::gaussian_log_prob_from_noise(eps, p.log_std);
  nets::PolicySample q;
  if (antithetic) {
    q.raw = at::cat({p.mean + noise, p.mean - noise}, 0);
    lp = at::cat({lp, lp}, 0);
  } else {
    q.raw = p.mean + noise;
  }
  q.action = q.raw;
  q.log_prob = lp;
  q.mean = p.mean;
  q.log_std = p.log_std;
  return q;
}

at::Tensor Vild::reward(const at::Tensor& obs, const at::Tensor& act) {
  c10::NoGradGuard no_grad;
  return reward_from_output(reward_net_->forward(obs, act), output_);
}

Metrics Vild::pretrain() {
  // spec §5.7: epochs = ceil(bc_steps / (N / B)) passes over the demos in file order (no shuffle),
  // batches of B (the last partial one kept), loss 1/2 mean((mu_psi(s, u, k) - u)^2), fresh Adam
  const int64_t n = demos_.rows(), b = common_.batch_size;
  if (config_.bc_steps == 0 || pretrained_) return {};
  const auto epochs = static_cast<int64_t>(
      std::ceil(static_cast<double>(config_.bc_steps) / (static_cast<double>(n) / static_cast<double>(b))));
  torch::optim::Adam optim(psi_params_, torch::optim::AdamOptions(config_.psi_lr));
  double last = 0;
  int64_t steps = 0;
  for (int64_t e = 0; e < epochs; ++e) {
    for (int64_t start = 0; start < n; start += b) {
      const int64_t len = std::min(b, n - start);
      const at::Tensor s = demos_.states.narrow(0, start, len), u = demos_.actions.narrow(0, start, len);
      const at::Tensor k = demos_.ids.narrow(0, start, len);
      const at::Tensor loss = 0.5 * (posterior_->forward(s, u, k).mean - u).pow(2).mean();
      optimizer_step(optim, loss);
      last = loss.item<double>();
      ++steps;
    }
  }
  pretrained_ = true;
  return {{"vild/bc_loss", last}, {"vild/bc_steps", static_cast<double>(steps)}};
}

double Vild::psi_step(const at::Tensor& idx, double entropy_weight) {
  const at::Tensor s = demos_.states.index_select(0, idx), u = demos_.actions.index_select(0, idx);
  const at::Tensor k = demos_.ids.index_select(0, idx);
  at::Tensor c;
  {
    c10::NoGradGuard no_grad;
    c = noise_->cov(k);
  }
  nets::PolicySample q = sample_posterior(s, u, k, config_.antithetic);
  const int64_t rep = q.action.size(0) / s.size(0);
  const at::Tensor u_r = rep == 1 ? u : u.repeat({rep, 1});
  const at::Tensor c_r = rep == 1 ? c : c.repeat({rep, 1});
  // the antithetic pairs share their state: its part of the reward net's first layer once
  const at::Tensor r = reward_from_output(reward_net_->forward_shared_obs(s, q.action), output_);
  const at::Tensor loss =
      vild_psi_loss(r, q.log_prob, noise_->data_term(u_r, q.action, c_r), c_r, q.mean, q.log_std,
                    entropy_weight, config_.psi_coef, config_.psi_penalty, config_.min_cov_scale);
  psi_optim_->zero_grad();
  // gradients into psi only (the reward net is not stepped here, spec §5.3)
  torch::autograd::backward({loss}, {}, c10::nullopt, false, psi_params_);
  nets::adam_step(*psi_optim_);
  return loss.item<double>();
}

double Vild::omega_step(const at::Tensor& idx) {
  const at::Tensor s = demos_.states.index_select(0, idx), u = demos_.actions.index_select(0, idx);
  const at::Tensor k = demos_.ids.index_select(0, idx);
  at::Tensor a;
  {
    c10::NoGradGuard no_grad;
    a = sample_posterior(s, u, k, false).action;
  }
  const at::Tensor c = noise_->cov(k);
  // the trace term's closed form holds for the Gaussian model only
  const double noise_t =
      noise_->distribution() == nets::NoiseDistribution::kGaussian ? config_.noise_t : 0.0;
  const at::Tensor loss =
      vild_omega_loss(noise_->data_term(u, a, c), noise_->log_norm_term(c), c, noise_t);
  optimizer_step(*noise_optim_, loss);
  return loss.item<double>();
}

std::pair<at::Tensor, at::Tensor> Vild::reward_rows(const at::Tensor& uniform_idx) {
  if (is_ == VildIs::kNone) return {uniform_idx, at::Tensor()};
  at::Tensor score;
  {
    c10::NoGradGuard no_grad;
    // the reference's 1 / geometric mean of C_k, or the paper's ||vec C_k^-1||_1 (Eq. 14)
    score = paper_is_ ? noise_->cov(at::arange(demos_.num_demonstrators, at::kLong)).reciprocal().sum(1)
                      : noise_->geo_mean_cov().to(at::kDouble).reciprocal();
  }
  const IsDistribution d = vild_is_distribution_from_score(score, is_);
  at::Tensor ks;
  const at::Tensor idx = vild_is_draw(demos_.demonstrator_rows, d.probs, uniform_idx.size(0),
                                      config_.is_reference_draw, gen_, &ks);
  return {idx, is_ == VildIs::kSamplingOnly ? at::Tensor() : d.weights.index_select(0, ks)};
}

double Vild::entropy_weight(const RlTrainer& trainer) const {
  return config_.entropy_weight >= 0 ? config_.entropy_weight : trainer.entropy_coef();
}

Vild::FirstPair Vild::first_pair(double entropy_weight) {
  FirstPair f;
  f.idx = uniform_index(demos_.rows(), common_.batch_size, gen_);
  const double t0 = now_seconds();
  f.psi_loss = psi_step(f.idx, entropy_weight);
  const double t1 = now_seconds();
  f.omega_loss = omega_step(f.idx);
  f.psi_s = t1 - t0;
  f.omega_s = now_seconds() - t1;
  return f;
}

void Vild::prepare_next_update(RlTrainer& trainer) {
  VILD_CHECK(!prepared_, "VILD prepare_next_update: the next update's first q_psi/omega pair is "
             "already prepared; call update() before preparing another");
  std::vector<double> cov_before = current_cov_estimate();
  prepared_ = first_pair(entropy_weight(trainer));
  prepared_->cov_before = std::move(cov_before);
}

Metrics Vild::update(const TransitionBatch& agent, RlTrainer& trainer, int64_t total_step) {
  VILD_CHECK(agent.size() > 0, "VILD update: empty agent batch");
  VILD_CHECK(agent.obs.size(1) == demos_.obs_dim() && agent.act.size(1) == demos_.act_dim(),
             "VILD update: agent batch has obs/act dims ", agent.obs.size(1), "/",
             agent.act.size(1), " but the demonstrations have ", demos_.obs_dim(), "/",
             demos_.act_dim());
  const double ew = entropy_weight(trainer);
  const int64_t n = demos_.rows(), b = common_.batch_size;
  // spec §5.2: a (q_psi, omega) pair on the first index (made ahead by prepare_next_update, or
  // now), q_step - 1 more on fresh ones
  const FirstPair first = prepared_ ? std::move(*prepared_) : first_pair(ew);
  prepared_.reset();
  const at::Tensor idx0 = first.idx;
  // the parts' wall times go to the run's time breakdown (summary.json "time")
  double psi_s = first.psi_s, omega_s = first.omega_s;
  double psi_loss = first.psi_loss, omega_loss = first.omega_loss;
  const int qs = q_step_at(total_step);
  for (int i = 1; i < qs; ++i) {
    const at::Tensor idx = uniform_index(n, b, gen_);
    const double t0 = now_seconds();
    psi_loss = psi_step(idx, ew);
    const double t1 = now_seconds();
    omega_loss = omega_step(idx);
    psi_s += t1 - t0;
    omega_s += now_seconds() - t1;
  }
  const double t_reward = now_seconds();
  // reward step (spec §5.6): real rows (s, a~ ~ q_psi(.|s, u, k)), fake rows the agent's (s, a)
  auto [idx_r, w] = reward_rows(idx0);
  const at::Tensor s = demos_.states.index_select(0, idx_r), u = demos_.actions.index_select(0, idx_r);
  const at::Tensor k = demos_.ids.index_select(0, idx_r);
  at::Tensor a;
  {
    c10::NoGradGuard no_grad;
    a = sample_posterior(s, u, k, false).action;
  }
  const at::Tensor x_real = at::cat({s, a}, 1), x_fake = at::cat({agent.obs, agent.act}, 1);
  at::Tensor f_real, f_fake;
  // the loss (Eq. 13's reward part) and the gradient penalty: two graphs, beside each other on
  // the RL trainer's update threads
  const PenalisedStep step = gradient_penalised_step(
      *reward_optim_,
      [&] {
        f_real = reward_net_->logits(x_real);
        f_fake = reward_net_->logits(x_fake);
        if (output_ == RewardOutput::kLinear)
          return vild_linear_reward_loss(reward_net_->transform(f_real), reward_net_->transform(f_fake), w);
        return vild_bce_reward_loss(f_real, f_fake, w, output_ == RewardOutput::kLogSigmoidNeg);
      },
      [this](const at::Tensor& x) { return reward_net_->forward(x); }, x_real, x_fake,
      common_.gp_mode, common_.gp_lambda, common_.gp_center, gen_, trainer.update_pool());
  const at::Tensor& loss = step.loss;
  const at::Tensor& gp = step.penalty;
  const double reward_s = now_seconds() - t_reward;
  Metrics m;
  m.emplace_back("vild/psi_loss", psi_loss);
  m.emplace_back("vild/omega_loss", omega_loss);
  m.emplace_back("vild/reward_loss", loss.item<double>());
  m.emplace_back("vild/gp", gp.item<double>());
  {
    c10::NoGradGuard no_grad;
    m.emplace_back("vild/reward_real", reward_from_output(reward_net_->transform(f_real.detach()), output_)
                                           .mean().item<double>());
    m.emplace_back("vild/reward_fake", reward_from_output(reward_net_->transform(f_fake.detach()), output_)
                                           .mean().item<double>());
    m.emplace_back("vild/is_weight_mean", w.defined() ? w.mean().item<double>() : 1.0);
    m.emplace_back("vild/q_step", static_cast<double>(qs));
    m.emplace_back("vild/entropy_weight", ew);
  }
  m.emplace_back("time/q_psi_ms", 1e3 * psi_s);
  m.emplace_back("time/omega_ms", 1e3 * omega_s);
  m.emplace_back("time/reward_ms", 1e3 * reward_s);  // with the gradient penalty
  return m;
}

void Vild::perturb_executed_actions(at::Tensor& actions) {
  // spec §2.4 step 5: u = a + noise_t N(0, I) is executed, a is stored (Sigma_k = noise_t^2 I)
  // from a stream of its own (the reference draws it from numpy's generator, apart from torch's
  // that q_psi samples with), so that the loop's schedule may run the next update's first pair
  // before this env step (prepare_next_update) without changing any draw
  if (config_.noise_t == 0.0) return;
  actions.add_(at::randn(actions.sizes(), perturb_gen_, actions.options()), config_.noise_t);
}

std::vector<double> Vild::cov_estimate() const {
  // as the last update left them: a prepared first pair (prepare_next_update) belongs to the next
  if (prepared_) return prepared_->cov_before;
  return current_cov_estimate();
}

std::vector<double> Vild::current_cov_estimate() const {
  c10::NoGradGuard no_grad;
  const at::Tensor c = noise_->mean_cov().to(at::kDouble).contiguous();
  return std::vector<double>(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
}

std::vector<std::string> Vild::progress_columns() const { return cov_columns(demos_.num_demonstrators); }

std::vector<double> Vild::progress_values() const { return cov_column_values(cov_estimate()); }

std::string Vild::summary_json() const {
  const std::vector<double> est = cov_estimate();
  Json o = Json::object();
  set_cov_summary(o, est, demos_.true_cov);
  Json v = Json::object();
  v["is"] = to_string(is_);
  v["reward"] = output_ == RewardOutput::kLinear ? "linear"
                                            : output_ == RewardOutput::kSoftplus ? "logsigmoid"
                                                                                 : "logsigmoid-negative";
  v["demonstrators"] = demos_.num_demonstrators;
  v["demo_rows"] = demos_.rows();
  v["q_step"] = q_step_;
  v["noise"] = config_.noise;
  v["q_step_switch"] = q_step_switch_;
  v["is_distribution"] = config_.is_distribution;
  v["posterior"] = config_.posterior;
  o["vild"] = v;
  return dump_json(o);
}

std::string Vild::final_report() const { return cov_report("VILD", cov_estimate(), demos_); }

void Vild::save(torch::serialize::OutputArchive& archive) const {
  auto sub = [&](const char* key, const auto& saveable) {
    torch::serialize::OutputArchive a;
    saveable.save(a);
    archive.write(key, a);
  };
  sub("reward_net", *reward_net_);
  sub("noise", *noise_);
  sub("posterior", *posterior_);
  sub("reward_optim", *reward_optim_);
  sub("noise_optim", *noise_optim_);
  sub("psi_optim", *psi_optim_);
  archive.write("rng", gen_.get_state());
  archive.write("perturb_rng", perturb_gen_.get_state());
  write_scalar(archive, "pretrained", pretrained_ ? 1.0 : 0.0);
  // the q_step schedule of the run that started (spec §2.5), kept across resumes
  write_scalar(archive, "q_step", static_cast<double>(q_step_));
  write_scalar(archive, "q_step_switch", q_step_switch_);
  // the next update's first pair, made ahead (prepare_next_update): its index and losses
  if (prepared_) {
    archive.write("prepared_idx", prepared_->idx);
    write_scalar(archive, "prepared_psi_loss", prepared_->psi_loss);
    write_scalar(archive, "prepared_omega_loss", prepared_->omega_loss);
    archive.write("prepared_cov_before",
                  at::tensor(prepared_->cov_before, at::TensorOptions(at::kDouble)));
  }
}

void Vild::load(torch::serialize::InputArchive& archive) {
  auto sub = [&](const char* key, auto& loadable) {
    torch::serialize::InputArchive a;
    archive.read(key, a);
    loadable.load(a);
  };
  sub("reward_net", *reward_net_);
  sub("noise", *noise_);
  sub("posterior", *posterior_);
  sub("reward_optim", *reward_optim_);
  sub("noise_optim", *noise_optim_);
  sub("psi_optim", *psi_optim_);
  at::Tensor rng;
  archive.read("rng", rng);
  gen_.set_state(rng);
  // a checkpoint of a build that drew the perturbation from rng keeps this run's fresh stream
  at::Tensor perturb_rng;
  if (archive.try_read("perturb_rng", perturb_rng)) perturb_gen_.set_state(perturb_rng);
  pretrained_ = read_scalar(archive, "pretrained") != 0.0;
  // a checkpoint written before the schedule was saved keeps this run's schedule
  at::Tensor t;
  if (archive.try_read("q_step_switch", t)) {
    q_step_switch_ = t.item<double>();
    q_step_ = static_cast<int>(read_scalar(archive, "q_step"));
  }
  prepared_.reset();
  at::Tensor idx;
  if (archive.try_read("prepared_idx", idx)) {
    FirstPair f;
    f.idx = idx;
    f.psi_loss = read_scalar(archive, "prepared_psi_loss");
    f.omega_loss = read_scalar(archive, "prepared_omega_loss");
    at::Tensor cov;
    archive.read("prepared_cov_before", cov);
    cov = cov.to(at::kDouble).contiguous();
    f.cov_before.assign(cov.data_ptr<double>(), cov.data_ptr<double>() + cov.numel());
    prepared_ = f;
  }
}

void add_options(CLI::App& app, VildConfig& c) {
  app.add_option("--is", c.is,
                 "VILD importance sampling: truncated (the paper's VILD (IS)), none (VILD without "
                 "IS), full, sampling-only")
      ->check(CLI::IsMember({"none", "truncated", "full", "sampling-only"}))
      ->capture_default_str();
  app.add_option("--reward", c.reward,
                 "VILD reward: auto (linear for MuJoCo, logsigmoid for Pendulum/LunarLander), "
                 "linear (5 sigmoid) or logsigmoid (BCE)")
      ->check(CLI::IsMember({"auto", "linear", "logsigmoid"}))
      ->capture_default_str();
  app.add_option("--vild.is-reference-draw", c.is_reference_draw,
                 "true: the reference's IS row draw i + pool[0]; false: pool[i] (reference_spec 10.3)")
      ->capture_default_str();
  app.add_option("--vild.q-step", c.q_step, "(q_psi, omega) steps per reward step (-1: 10 on-policy, 1 SAC)")
      ->capture_default_str();
  app.add_option("--vild.q-step-until", c.q_step_until, "q_step applies until this fraction of the steps")
      ->capture_default_str();
  app.add_option("--vild.psi-std", c.psi_std, "q_psi std: auto, free or state")
      ->check(CLI::IsMember({"auto", "free", "state"}))
      ->capture_default_str();
  app.add_option("--vild.psi-lr", c.psi_lr, "q_psi learning rate")->capture_default_str();
  app.add_option("--vild.psi-penalty", c.psi_penalty, "q_psi mean/log-std penalty (paper: 0)")
      ->capture_default_str();
  app.add_option("--vild.min-cov-scale", c.min_cov_scale, "Scale the q_psi loss by min C (paper: false)")
      ->capture_default_str();
  app.add_option("--vild.entropy-weight", c.entropy_weight,
                 "q_psi entropy weight (-1: the RL trainer's entropy coefficient; paper Eq. 13: 1)")
      ->capture_default_str();
  app.add_option("--vild.noise-t", c.noise_t, "Sigma_k = noise_t^2 I (executed-action perturbation)")
      ->capture_default_str();
  app.add_option("--vild.bc-steps", c.bc_steps, "q_psi behaviour-cloning pre-training steps")
      ->capture_default_str();
  app.add_option("--vild.noise", c.noise, "Noise model p_omega: gaussian (Eq. 11) or laplace")
      ->check(CLI::IsMember({"gaussian", "laplace"}))
      ->capture_default_str();
  app.add_option("--vild.omega-init", c.omega_init, "Initial log covariance")->capture_default_str();
  app.add_option("--vild.reward-clip", c.reward_clip, "Bound of the linear reward")->capture_default_str();
  app.add_option("--vild.is-distribution", c.is_distribution,
                 "VILD IS p(k): geo-mean (reference: 1 / geometric-mean C_k) or paper (Eq. 14: "
                 "||vec C_k^-1||_1)")
      ->check(CLI::IsMember({"geo-mean", "paper"}))
      ->capture_default_str();
  app.add_option("--vild.posterior", c.posterior,
                 "VILD q_psi samples: tanh (reference: tanh(mu + sigma eps)) or gaussian (Eq. 12: "
                 "mu + sigma eps)")
      ->check(CLI::IsMember({"tanh", "gaussian"}))
      ->capture_default_str();
}

}  // namespace vild::algo
