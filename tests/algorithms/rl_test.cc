// GAE, TRPO, PPO and SAC: losses on hand-made tensors, then trainer updates and save/load.
#include <ATen/Context.h>
#include <ATen/Functions.h>
#include <ATen/Parallel.h>
#include <ATen/TensorOperators.h>
#include <c10/core/GradMode.h>
#include <gtest/gtest.h>
#include <torch/csrc/autograd/autograd.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "tests/test_fixture.h"
#include "tests/algorithms/rl_oracles.h"
#include "algorithms/rl/gae.h"
#include "algorithms/rl/ppo.h"
#include "algorithms/rl/sac.h"
#include "algorithms/rl/trpo.h"
#include "nets/module_utils.h"
#include "vild/error.h"
#include "vild/replay_buffer.h"
#include "vild/reward_function.h"

namespace vild::algo {
namespace {

class RlTest : public test::SeededTest {};

at::Tensor vec(std::vector<float> v) { return at::tensor(v); }

void expect_close(const at::Tensor& a, std::vector<float> b, double tol = 1e-5) {
  ASSERT_EQ(a.numel(), static_cast<int64_t>(b.size()));
  for (size_t i = 0; i < b.size(); ++i) {
    EXPECT_NEAR(a[static_cast<int64_t>(i)].item<double>(), b[i], tol) << "index " << i;
  }
}

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid())))
      .string();
}

// ---- GAE (spec §3.1) ----

TEST_F(RlTest, GaeTerminalMatchesHandComputation) {
  GaeOptions opt;
  opt.gamma = 0.9;
  opt.lambda = 0.8;
  opt.normalize = false;
  auto out =
      compute_gae(vec({1, 2, 3}), vec({0.5, 1.0, 1.5}), {}, vec({0, 0, 1}), vec({0, 0, 0}), opt);
  // A2 = 3 - 1.5; A1 = 2 + .9*1.5 - 1 + .72*A2; A0 = 1 + .9*1 - .5 + .72*A1
  expect_close(out.advantages, {3.8696f, 3.43f, 1.5f});
  expect_close(out.returns, {4.3696f, 4.43f, 3.0f});
}

TEST_F(RlTest, GaeTruncatedRowsReferenceVsBootstrap) {
  // episode 1 = rows 0-1 (terminal), episode 2 = rows 2-3 (time limit at row 3)
  const at::Tensor r = vec({1, 1, 1, 1}), v = vec({0.2f, 0.4f, 0.6f, 0.8f});
  const at::Tensor nv = vec({0.4f, 9.0f, 0.8f, 2.0f});
  const at::Tensor term = vec({0, 1, 0, 0}), trunc = vec({0, 0, 0, 1});
  GaeOptions opt;
  opt.gamma = 0.5;
  opt.lambda = 0.5;
  opt.normalize = false;
  // reference: the time limit is terminal
  auto ref = compute_gae(r, v, {}, term, trunc, opt);
  expect_close(ref.advantages, {1.15f, 0.6f, 0.85f, 0.2f});
  // corrected: row 3 bootstraps from V(next_obs) = 2; the terminal row 1 still ignores its 9
  opt.bootstrap = true;
  auto boot = compute_gae(r, v, nv, term, trunc, opt);
  expect_close(boot.advantages, {1.15f, 0.6f, 1.1f, 1.2f});
  expect_close(boot.returns, {1.35f, 1.0f, 1.7f, 2.0f});
  // a batch that ends mid-episode bootstraps its last row too
  auto open = compute_gae(vec({1}), vec({0.5}), vec({3}), vec({0}), vec({0}), opt);
  expect_close(open.advantages, {1 + 0.5f * 3 - 0.5f});
  // next_values are required when bootstrapping
  EXPECT_THROW(compute_gae(r, v, {}, term, trunc, opt), vild::Error);
}

TEST_F(RlTest, GaeNormalisesWithUnbiasedStd) {
  GaeOptions opt;
  auto out =
      compute_gae(at::randn({50}), at::randn({50}), {}, at::zeros({50}), at::zeros({50}), opt);
  EXPECT_NEAR(out.advantages.mean().item<double>(), 0.0, 1e-5);
  EXPECT_NEAR(out.advantages.std().item<double>(), 1.0, 1e-5);
}

// ---- TRPO pieces (spec §3.2) ----

TEST_F(RlTest, ConjugateGradientSolvesSpdSystem) {
  const at::Tensor a = at::tensor({4.0f, 1.0f, 1.0f, 3.0f}).view({2, 2});
  auto avp = [&](const at::Tensor& p) { return at::mv(a, p); };
  at::Tensor x = conjugate_gradient(avp, vec({1, 2}), 10);
  expect_close(x, {1.0f / 11, 7.0f / 11}, 1e-6);
  // a random 6x6 SPD system converges in 6 (exact arithmetic) to 10 iterations
  at::Tensor q = at::randn({6, 6}, at::kDouble);
  at::Tensor spd = at::mm(q, q.t()) + at::eye(6, at::kDouble);
  at::Tensor b = at::randn({6}, at::kDouble);
  at::Tensor sol =
      conjugate_gradient([&](const at::Tensor& p) { return at::mv(spd, p); }, b, 10, 1e-20);
  EXPECT_TRUE(at::allclose(at::mv(spd, sol), b, 1e-6, 1e-8));
  // one iteration is a steepest-descent step, not the solution
  at::Tensor one = conjugate_gradient([&](const at::Tensor& p) { return at::mv(spd, p); }, b, 1);
  EXPECT_FALSE(at::allclose(at::mv(spd, one), b, 1e-3, 1e-3));
}

// TRPO's shs_from_cg: after few iterations (x not the solution) CG's residual still gives
// x^T A x = x^T (b - r), in float32 on a 200-dim system as in an update
TEST_F(RlTest, ConjugateGradientResidualGivesCurvature) {
  at::Tensor q = at::randn({200, 200});
  at::Tensor spd = at::mm(q, q.t()) / 200.0 + 0.1 * at::eye(200);
  at::Tensor b = at::randn({200});
  auto avp = [&](const at::Tensor& p) { return at::mv(spd, p); };
  at::Tensor r;
  at::Tensor x = conjugate_gradient(avp, b, 5, 1e-10, &r);
  EXPECT_GT((at::mv(spd, x) - b).norm().item<double>(), 1e-2 * b.norm().item<double>());
  const double exact = x.dot(at::mv(spd, x)).item<double>();
  EXPECT_NEAR(x.dot(b - r).item<double>(), exact, 1e-4 * std::abs(exact));
  EXPECT_TRUE(at::equal(x, conjugate_gradient(avp, b, 5, 1e-10)));
}

TEST_F(RlTest, LineSearchAcceptsBacktracksAndRejects) {
  // loss (x - 3)^2 from x0 = 0: gradient -6, loss0 = 9
  int calls = 0;
  auto loss = [&](const at::Tensor& x) {
    ++calls;
    return std::pow(x.item<double>() - 3.0, 2);
  };
  const at::Tensor x0 = vec({0});
  // full step 4: improvement 8 of expected 24 (ratio 1/3 > 0.1) -> accepted at once
  auto a = line_search(loss, x0, vec({4}), 6.0 * 4, 9.0);
  EXPECT_TRUE(a.accepted);
  EXPECT_DOUBLE_EQ(a.step_fraction, 1.0);
  EXPECT_EQ(a.evaluations, 1);
  EXPECT_NEAR(a.params.item<double>(), 4.0, 1e-6);
  // full step 10 overshoots (loss 49); half step 5: (9 - 4) / 30 = 1/6 > 0.1 -> accepted
  auto b = line_search(loss, x0, vec({10}), 6.0 * 10, 9.0);
  EXPECT_TRUE(b.accepted);
  EXPECT_DOUBLE_EQ(b.step_fraction, 0.5);
  EXPECT_EQ(b.evaluations, 2);
  EXPECT_DOUBLE_EQ(b.loss, 4.0);
  // a loss that never improves: all 10 fractions tried, x0 returned
  auto never = [](const at::Tensor& x) { return 9.0 + 100 * x.item<double>() * x.item<double>(); };
  auto c = line_search(never, x0, vec({4}), 24.0, 9.0, 10, 0.1);
  EXPECT_FALSE(c.accepted);
  EXPECT_EQ(c.evaluations, 10);
  EXPECT_TRUE(at::equal(c.params, x0));
  EXPECT_DOUBLE_EQ(c.step_fraction, 0.0);
  // a small improvement below the accept ratio is rejected too
  auto tiny = [](const at::Tensor& x) { return 9.0 - 0.01 * x.item<double>(); };
  EXPECT_FALSE(line_search(tiny, x0, vec({1}), 6.0, 9.0).accepted);
}

// explicit F = (1/N) J^T M J + S + damping I, J built row by row with autograd
at::Tensor explicit_fisher(nets::GaussianPolicyImpl& p, const at::Tensor& obs, double damping,
                           bool bug) {
  auto params = p.parameters();
  const int64_t np = nets::num_parameters(p), n = obs.size(0), da = p.act_dim();
  auto gp = p.forward(obs);
  at::Tensor mu = gp.mean.reshape({-1});
  at::Tensor m = at::exp(-2 * gp.log_std.detach()).reshape({-1});
  at::Tensor j = at::zeros({n * da, np});
  for (int64_t r = 0; r < n * da; ++r) {
    auto g = torch::autograd::grad({mu[r]}, params, {}, true, false, /*allow_unused=*/true);
    int64_t off = 0;
    for (size_t i = 0; i < params.size(); ++i) {
      const int64_t k = params[i].numel();
      if (i > 0 && g[i].defined()) j[r].narrow(0, off, k).copy_(g[i].reshape({-1}));
      off += k;
    }
  }
  at::Tensor f = at::mm(j.t() * m, j) / static_cast<double>(n);
  const int64_t s = bug ? std::min(n * da, np) : da;
  f.diagonal().narrow(0, 0, s).add_(2.0);
  f.diagonal().add_(damping);
  return f.detach();
}

// the hand-written product and the autograd oracle against F itself, on both activations the
// specs use (tanh: TRPO's default; relu: robosuite)
TEST_F(RlTest, FisherVectorProductMatchesExplicitFisher) {
  for (auto act : {nets::Activation::kTanh, nets::Activation::kRelu}) {
    nets::GaussianPolicy p(
        nets::GaussianPolicyOptions(3, 2).hidden({4, 3}).activation(act).log_std_init(-0.3));
    const at::Tensor obs = at::randn({5, 3});
    const int64_t np = nets::num_parameters(*p);  // 2 + 16 + 15 + 8 = 41 > N d_a = 10
    ASSERT_EQ(np, 41);
    const at::Tensor v = at::randn({np});
    for (bool bug : {true, false}) {
      at::Tensor f = explicit_fisher(*p, obs, 0.1, bug);
      const at::Tensor fv = fisher_vector_product(*p, obs, v, 0.1, bug);
      const at::Tensor fv_oracle = oracle::AutogradFisher(*p, obs, 0.1, bug)(v);
      const bool relu = act == nets::Activation::kRelu;
      EXPECT_TRUE(at::allclose(fv, at::mv(f, v), 1e-4, 1e-5)) << "bug=" << bug << " relu=" << relu;
      EXPECT_TRUE(at::allclose(fv_oracle, at::mv(f, v), 1e-4, 1e-5))
          << "autograd oracle, bug=" << bug << " relu=" << relu;
    }
    // the bug adds 2 v on entries [d_a, N d_a) as well
    at::Tensor diff = fisher_vector_product(*p, obs, v, 0.1, true) -
                      fisher_vector_product(*p, obs, v, 0.1, false);
    EXPECT_TRUE(at::allclose(diff.narrow(0, 2, 8), 2 * v.narrow(0, 2, 8), 1e-5, 1e-6));
    EXPECT_TRUE(at::allclose(diff.narrow(0, 10, np - 10), at::zeros({np - 10}), 0, 1e-6));
    EXPECT_TRUE(at::allclose(diff.narrow(0, 0, 2), at::zeros({2}), 0, 1e-6));
    // repeated products on one GaussianFisher are linear and do not disturb each other
    GaussianFisher fisher(*p, obs, 0.1, true);
    at::Tensor fv = fisher(v);
    EXPECT_TRUE(at::allclose(fisher(2 * v), 2 * fv, 1e-5, 1e-6));
    EXPECT_TRUE(at::allclose(fisher(v), fv));
  }
}

TEST_F(RlTest, FisherRowBlocksSumToTheWholeBatchProduct) {
  nets::GaussianPolicy p(nets::GaussianPolicyOptions(3, 2).hidden({8, 6}).log_std_init(-0.2));
  const at::Tensor obs = at::randn({37, 3});
  const at::Tensor v = at::randn({nets::num_parameters(*p)});
  GaussianFisher whole(*p, obs, 0.1, true);
  const at::Tensor fv = whole(v);
  TaskPool two(2);
  for (int chunks : {2, 3, 37, 50}) {
    GaussianFisher inline_blocks(*p, obs, 0.1, true), pooled(*p, obs, 0.1, true);
    inline_blocks.set_row_chunks(chunks);
    pooled.set_row_chunks(chunks, &two);
    const at::Tensor a = inline_blocks(v), b = pooled(v);
    EXPECT_TRUE(at::allclose(a, fv, 1e-5, 1e-6))
        << chunks << " blocks: max difference " << (a - fv).abs().max().item<double>() << " of "
        << fv.abs().max().item<double>() << "; pooled " << (b - fv).abs().max().item<double>();
    EXPECT_TRUE(at::equal(a, b)) << "the pool changed the sum of " << chunks << " blocks";
  }
  EXPECT_THROW(whole.set_row_chunks(0), vild::Error);
}

TEST_F(RlTest, TrpoSurrogateAndKl) {
  const at::Tensor lp = vec({0.1f, -0.2f}), old = vec({0.0f, 0.0f}), adv = vec({1.0f, -2.0f});
  const double expect = -((std::exp(0.1) - 2 * std::exp(-0.2)) / 2 + 1e-4 * 3.0);
  EXPECT_NEAR(trpo_surrogate_loss(lp, old, adv, at::scalar_tensor(3.0), 1e-4).item<double>(),
              expect, 1e-6);
  const at::Tensor m = at::zeros({1, 1}), s = at::zeros({1, 1});
  EXPECT_NEAR(gaussian_kl(m, s, m + 1, s).item<double>(), 0.5, 1e-6);
  EXPECT_NEAR(gaussian_kl(m, s, m, s + std::log(2.0)).item<double>(), std::log(2.0) + 1.0 / 8 - 0.5,
              1e-6);
}

// ---- synthetic on-policy data: 2 episodes, rewards favour small actions ----

struct OnPolicyData {
  TransitionBatch batch;
  at::Tensor rewards;
};

OnPolicyData make_on_policy_data(RlTrainer& t, int64_t n, int obs_dim) {
  OnPolicyData d;
  d.batch.obs = at::randn({n, obs_dim});
  d.batch.next_obs = at::randn({n, obs_dim});
  d.batch.act = t.act(d.batch.obs, false);
  d.batch.reward = -d.batch.act.square().sum(-1);
  d.batch.terminated = at::zeros({n});
  d.batch.truncated = at::zeros({n});
  d.batch.terminated[n / 2 - 1] = 1;
  d.batch.truncated[n - 1] = 1;
  d.rewards = d.batch.reward;
  return d;
}

double metric(const Metrics& m, const std::string& key) {
  for (const auto& kv : m) {
    if (kv.first == key) return kv.second;
  }
  ADD_FAILURE() << "missing metric " << key;
  return 0;
}

template <typename Trainer>
void save_load(Trainer& from, Trainer& to, const std::string& name) {
  const std::string path = temp_path(name);
  torch::serialize::OutputArchive out;
  from.save(out);
  out.save_to(path);
  torch::serialize::InputArchive in;
  in.load_from(path);
  to.load(in);
  std::filesystem::remove(path);
}

TEST_F(RlTest, TrpoConfigDefaultsAreTheReference) {
  TrpoConfig c;
  EXPECT_EQ(c.hidden, (std::vector<int64_t>{100, 100}));
  EXPECT_EQ(c.activation, nets::Activation::kTanh);
  EXPECT_DOUBLE_EQ(c.gamma, 0.995);
  EXPECT_DOUBLE_EQ(c.lambda, 0.97);
  EXPECT_EQ(c.value_epochs, 3);
  EXPECT_EQ(c.value_minibatch, 128);
  EXPECT_EQ(c.cg_iters, 10);
  EXPECT_DOUBLE_EQ(c.damping, 0.1);
  EXPECT_DOUBLE_EQ(c.max_kl, 0.01);
  EXPECT_EQ(c.max_backtracks, 10);
  EXPECT_DOUBLE_EQ(c.accept_ratio, 0.1);
  EXPECT_DOUBLE_EQ(c.entropy_coef, 1e-4);
  EXPECT_TRUE(c.fisher_damping_bug);
  EXPECT_FALSE(c.bootstrap_truncated);
  c.max_kl = 0;
  EXPECT_THROW(c.validate(), vild::Error);
}

TEST_F(RlTest, TrpoUpdateImprovesSurrogateWithinTrustRegion) {
  for (bool bug : {true, false}) {
    TrpoConfig cfg;
    cfg.hidden = {32, 32};
    cfg.fisher_damping_bug = bug;
    Trpo trpo(5, 2, cfg);
    auto d = make_on_policy_data(trpo, 200, 5);
    Metrics m = trpo.update_batch(d.batch, d.rewards);
    EXPECT_EQ(metric(m, "trpo/accepted"), 1.0);
    EXPECT_LT(metric(m, "loss/policy_after"), metric(m, "loss/policy"));
    EXPECT_GT(metric(m, "trpo/kl"), 0.0);
    EXPECT_LT(metric(m, "trpo/kl"), 2 * cfg.max_kl);
    EXPECT_EQ(trpo.num_updates(), 1);
  }
}

TEST_F(RlTest, TrpoSubsampledFisherStillStepsWithinTrustRegion) {
  TrpoConfig cfg;
  cfg.hidden = {32, 32};
  cfg.fisher_stride = 5;
  Trpo trpo(5, 2, cfg);
  auto d = make_on_policy_data(trpo, 300, 5);
  Metrics m = trpo.update_batch(d.batch, d.rewards);
  EXPECT_EQ(metric(m, "trpo/accepted"), 1.0);
  EXPECT_LT(metric(m, "trpo/kl"), 3 * cfg.max_kl);
  cfg.fisher_stride = 0;
  EXPECT_THROW(cfg.validate(), vild::Error);
}

// the hand-written passes of Trpo::update_batch (Fisher products, surrogate gradient, value
// regression) against the autograd oracle on both activations the specs use (tanh: TRPO's
// default; relu: robosuite) and both settings of each CG option: shs from CG's residual or from
// an extra Fisher product, the Fisher of the whole batch or of every 5th row
TEST_F(RlTest, TrpoUpdateMatchesTheAutogradOracle) {
  for (auto act : {nets::Activation::kTanh, nets::Activation::kRelu}) {
    for (bool shs_from_cg : {true, false}) {
      for (int stride : {1, 5}) {
        TrpoConfig cfg;
        cfg.hidden = {16, 16};
        cfg.activation = act;
        cfg.shs_from_cg = shs_from_cg;
        cfg.fisher_stride = stride;
        Trpo a(4, 2, cfg);
        Trpo b(4, 2, cfg);
        nets::hard_update(*b.policy(), *a.policy());
        nets::hard_update(*b.value(), *a.value());
        // acting draws from the trainer's stream: keep it out of a and b (same minibatches)
        Trpo source(4, 2, cfg);
        auto d = make_on_policy_data(source, 150, 4);  // two value minibatches, 128 + 22 rows
        Metrics ma = a.update_batch(d.batch, d.rewards);
        Metrics mb = oracle::trpo_update(b, d.batch, d.rewards);
        const std::string where = std::string("relu=") +
                                  (act == nets::Activation::kRelu ? "1" : "0") +
                                  " shs_from_cg=" + (shs_from_cg ? "1" : "0") +
                                  " fisher_stride=" + std::to_string(stride);
        EXPECT_NEAR(metric(ma, "loss/policy"), metric(mb, "loss/policy"), 1e-6) << where;
        EXPECT_NEAR(metric(ma, "trpo/kl"), metric(mb, "trpo/kl"), 1e-5) << where;
        EXPECT_GT(metric(mb, "trpo/kl"), 0.0) << where << ": the oracle's step was rejected";
        EXPECT_EQ(metric(ma, "trpo/step_fraction"), metric(mb, "trpo/step_fraction")) << where;
        EXPECT_TRUE(at::allclose(nets::flat_parameters(*a.policy()),
                                 nets::flat_parameters(*b.policy()), 1e-3, 1e-5))
            << where;
        EXPECT_NEAR(metric(ma, "loss/value"), metric(mb, "loss/value"),
                    1e-6 * std::abs(metric(mb, "loss/value")))
            << where;
        EXPECT_TRUE(at::allclose(nets::flat_parameters(*a.value()),
                                 nets::flat_parameters(*b.value()), 1e-4, 1e-6))
            << where;
      }
    }
  }
}

TEST_F(RlTest, TrpoUpdateThreadsDoNotChangeTheUpdate) {
  TrpoConfig cfg;
  cfg.hidden = {16, 16};
  Trpo one(4, 2, cfg);
  cfg.update_threads = 2;
  Trpo two(4, 2, cfg);
  nets::hard_update(*two.policy(), *one.policy());
  nets::hard_update(*two.value(), *one.value());
  Trpo source(4, 2, cfg);  // acting draws from the trainer's stream: keep it out of one and two
  auto d = make_on_policy_data(source, 150, 4);
  for (int u = 0; u < 3; ++u) {
    Metrics m1 = one.update_batch(d.batch, d.rewards);
    Metrics m2 = two.update_batch(d.batch, d.rewards);
    EXPECT_EQ(metric(m1, "loss/value"), metric(m2, "loss/value"));
    EXPECT_EQ(metric(m1, "trpo/kl"), metric(m2, "trpo/kl"));
  }
  EXPECT_TRUE(
      at::equal(nets::flat_parameters(*one.policy()), nets::flat_parameters(*two.policy())));
  EXPECT_TRUE(at::equal(nets::flat_parameters(*one.value()), nets::flat_parameters(*two.value())));
  cfg.update_threads = 0;
  EXPECT_THROW(cfg.validate(), vild::Error);
}

TEST_F(RlTest, TrpoSaveLoadGivesIdenticalOutputsAndUpdates) {
  TrpoConfig cfg;
  cfg.hidden = {16, 16};
  Trpo a(4, 2, cfg);
  auto d = make_on_policy_data(a, 150, 4);
  a.update_batch(d.batch, d.rewards);
  cfg.seed = 99;
  Trpo b(4, 2, cfg);
  save_load(a, b, "trpo_ckpt.pt");
  EXPECT_TRUE(at::equal(a.act(d.batch.obs, true), b.act(d.batch.obs, true)));
  EXPECT_TRUE(
      at::equal(a.log_prob(d.batch.obs, d.batch.act), b.log_prob(d.batch.obs, d.batch.act)));
  EXPECT_TRUE(at::equal(a.act(d.batch.obs, false), b.act(d.batch.obs, false)));  // same rng
  a.update_batch(d.batch, d.rewards);
  b.update_batch(d.batch, d.rewards);
  EXPECT_TRUE(at::equal(nets::flat_parameters(*a.policy()), nets::flat_parameters(*b.policy())));
  EXPECT_TRUE(at::equal(nets::flat_parameters(*a.value()), nets::flat_parameters(*b.value())));
  EXPECT_EQ(b.num_updates(), 2);
}

TEST_F(RlTest, OnPolicyUpdateFromBuffer) {
  TrpoConfig cfg;
  cfg.hidden = {8};
  Trpo trpo(3, 1, cfg);
  ReplayBuffer buf(100, 3, 1);
  EnvReward env_reward;
  EXPECT_THROW(trpo.update(buf, env_reward), vild::Error);
  std::vector<float> obs(3 * 20), act(20), rew(20), next(3 * 20);
  std::vector<uint8_t> term(20, 0), trunc(20, 0);
  for (size_t i = 0; i < obs.size(); ++i) obs[i] = next[i] = std::sin(static_cast<float>(i));
  for (size_t i = 0; i < 20; ++i) act[i] = rew[i] = std::cos(static_cast<float>(i));
  trunc[19] = 1;
  buf.add(obs.data(), act.data(), rew.data(), next.data(), term.data(), trunc.data(), nullptr, 20);
  Metrics m = trpo.update(buf, env_reward);
  EXPECT_EQ(metric(m, "policy/batch_rows"), 20.0);
  EXPECT_TRUE(trpo.on_policy());
  EXPECT_EQ(trpo.name(), "trpo");
  EXPECT_EQ(trpo.batch_size(), 1000);
}

// ---- PPO (spec §3.3) ----

TEST_F(RlTest, PpoClipLossAtTheBoundary) {
  // ratios 1.3, 1.1, 0.7, 0.9 with A = 1, 1, -1, -1 and eps 0.2:
  // min(1.3, 1.2) = 1.2, min(1.1, 1.2) = 1.1, min(-0.7, -0.8) = -0.8, min(-0.9, -0.8) = -0.9
  at::Tensor old = at::zeros({4});
  at::Tensor lp = at::log(vec({1.3f, 1.1f, 0.7f, 0.9f})).requires_grad_(true);
  const at::Tensor adv = vec({1, 1, -1, -1});
  at::Tensor loss = ppo_clip_loss(lp, old, adv, 0.2);
  EXPECT_NEAR(loss.item<double>(), -(1.2 + 1.1 - 0.8 - 0.9) / 4, 1e-6);
  loss.backward();
  // clipped rows carry no gradient; unclipped rows d/dlp(-rho A / 4) = -rho A / 4
  expect_close(lp.grad(), {0.0f, -1.1f / 4, 0.0f, 0.9f / 4}, 1e-6);
  // exactly at the boundary rho = 1 + eps (A > 0) and rho = 1 - eps (A < 0)
  at::Tensor at_edge = at::log(vec({1.2f, 0.8f}));
  EXPECT_NEAR(ppo_clip_loss(at_edge, at::zeros({2}), vec({2, -2}), 0.2).item<double>(),
              -(1.2 * 2 - 0.8 * 2) / 2, 1e-6);
}

TEST_F(RlTest, PpoUpdateAndKlEarlyStop) {
  PpoConfig cfg;
  EXPECT_EQ(cfg.epochs, 80);
  EXPECT_DOUBLE_EQ(cfg.clip, 0.2);
  EXPECT_DOUBLE_EQ(cfg.kl_stop_factor * cfg.target_kl, 0.015);
  EXPECT_EQ(cfg.activation, nets::Activation::kRelu);
  cfg.hidden = {16, 16};
  Ppo ppo(4, 2, cfg);
  auto d = make_on_policy_data(ppo, 200, 4);
  Metrics m = ppo.update_batch(d.batch, d.rewards);
  // all 80 epochs unless the KL passed 1.5 target_kl, which then stopped it
  EXPECT_EQ(metric(m, "ppo/epochs") < 80.0, metric(m, "ppo/kl") > 0.015)
      << metric(m, "ppo/epochs") << " epochs, kl " << metric(m, "ppo/kl");
  // a huge learning rate overshoots the KL at once: stop after the first epoch
  cfg.policy_lr = 0.5;
  Ppo fast(4, 2, cfg);
  auto d2 = make_on_policy_data(fast, 200, 4);
  Metrics m2 = fast.update_batch(d2.batch, d2.rewards);
  EXPECT_LT(metric(m2, "ppo/epochs"), 80.0);
  EXPECT_GT(metric(m2, "ppo/kl"), 0.015);
}

TEST_F(RlTest, PpoSaveLoadGivesIdenticalOutputsAndUpdates) {
  PpoConfig cfg;
  cfg.hidden = {16};
  cfg.epochs = 5;
  Ppo a(4, 2, cfg);
  auto d = make_on_policy_data(a, 100, 4);
  a.update_batch(d.batch, d.rewards);
  cfg.seed = 5;
  Ppo b(4, 2, cfg);
  save_load(a, b, "ppo_ckpt.pt");
  EXPECT_TRUE(at::equal(a.act(d.batch.obs, true), b.act(d.batch.obs, true)));
  a.update_batch(d.batch, d.rewards);
  b.update_batch(d.batch, d.rewards);
  EXPECT_TRUE(at::equal(nets::flat_parameters(*a.policy()), nets::flat_parameters(*b.policy())));
  EXPECT_TRUE(at::equal(nets::flat_parameters(*a.value()), nets::flat_parameters(*b.value())));
}

// ---- SAC (spec §3.4) ----

TEST_F(RlTest, SacCriticTargetByHand) {
  // y = r + m gamma (min(q1', q2') - alpha log pi')
  at::Tensor y =
      sac_critic_target(vec({1, 2}), vec({1, 0}), vec({3, 5}), vec({4, 1}), vec({-1, 2}), 0.5, 0.9);
  expect_close(y, {1 + 0.9f * (3 + 0.5f), 2.0f});
  // with antithetic rows, the loss equals MSE against the duplicated Q values
  const at::Tensor q1 = vec({1, 2}), q2 = vec({0, 1}), y2 = vec({1.5f, 2.5f, 0.5f, 3.0f});
  const double manual =
      ((at::cat({q1, q1}) - y2).square().mean() + (at::cat({q2, q2}) - y2).square().mean())
          .item<double>();
  EXPECT_NEAR(sac_critic_loss(q1, q2, y2).item<double>(), manual, 1e-6);
}

TEST_F(RlTest, SacTemperatureMovesTowardsTargetEntropy) {
  const double target = -2.0;  // -d_a for d_a = 2
  for (double lp : {5.0, -6.0}) {
    // lp = 5: entropy -5 below the target -2 -> alpha must grow; lp = -6: entropy 6 -> shrink
    at::Tensor log_alpha = at::zeros({1}).requires_grad_(true);
    at::Tensor loss = sac_alpha_loss(log_alpha, at::full({3}, lp), target);
    loss.backward();
    const double grad = log_alpha.grad().item<double>();
    EXPECT_NEAR(grad, -(lp + target), 1e-6);
    if (lp > -target) {
      EXPECT_LT(grad, 0.0);  // gradient descent raises log alpha
    } else {
      EXPECT_GT(grad, 0.0);
    }
  }
  // actor loss: -mean(q - alpha log pi) + 0.001 (mean mu^2 + mean log_std^2)
  at::Tensor l =
      sac_actor_loss(vec({1, 3}), vec({-1, 1}), 0.5, at::ones({1, 2}), at::full({1, 2}, 2.0), 1e-3);
  EXPECT_NEAR(l.item<double>(), -((1 + 0.5) + (3 - 0.5)) / 2 + 1e-3 * (1 + 4), 1e-6);
}

// a replay buffer with random transitions
ReplayBuffer make_buffer(int obs_dim, int act_dim, int64_t n) {
  ReplayBuffer buf(n, obs_dim, act_dim);
  at::Tensor obs = at::randn({n, obs_dim}), next = at::randn({n, obs_dim});
  at::Tensor act = at::rand({n, act_dim}) * 2 - 1, rew = at::randn({n});
  std::vector<uint8_t> term(static_cast<size_t>(n), 0), trunc(static_cast<size_t>(n), 0);
  for (int64_t i = 0; i < n; i += 7) term[static_cast<size_t>(i)] = 1;
  for (int64_t i = 3; i < n; i += 11) trunc[static_cast<size_t>(i)] = 1;
  buf.add(obs.data_ptr<float>(), act.data_ptr<float>(), rew.data_ptr<float>(),
          next.data_ptr<float>(), term.data(), trunc.data(), nullptr, n);
  return buf;
}

TEST_F(RlTest, SacUpdateMovesTargetsByTau) {
  SacConfig cfg;
  EXPECT_EQ(cfg.batch_size, 256);
  EXPECT_DOUBLE_EQ(cfg.tau, 0.005);
  EXPECT_EQ(cfg.random_steps, 10000);
  EXPECT_EQ(cfg.update_after, 1000);
  EXPECT_TRUE(cfg.antithetic);
  cfg.hidden = {32, 32};
  cfg.batch_size = 64;
  Sac sac(6, 3, cfg);
  EXPECT_DOUBLE_EQ(sac.target_entropy(), -3.0);
  EXPECT_DOUBLE_EQ(sac.entropy_coef(), 1.0);
  EXPECT_TRUE(
      at::equal(nets::flat_parameters(*sac.target_critic()), nets::flat_parameters(*sac.critic())));
  const at::Tensor critic_before = nets::flat_parameters(*sac.critic());
  const at::Tensor target_before = nets::flat_parameters(*sac.target_critic());
  ReplayBuffer buf = make_buffer(6, 3, 500);
  EnvReward r;
  Metrics m = sac.update(buf, r);
  for (const auto& kv : m) EXPECT_TRUE(std::isfinite(kv.second)) << kv.first;
  const at::Tensor critic_after = nets::flat_parameters(*sac.critic());
  EXPECT_FALSE(at::equal(critic_after, critic_before));
  EXPECT_TRUE(at::allclose(nets::flat_parameters(*sac.target_critic()),
                           0.995 * target_before + 0.005 * critic_after, 1e-5, 1e-7));
  EXPECT_NE(sac.entropy_coef(), 1.0);
  at::Tensor a = sac.act(at::randn({5, 6}), false);
  EXPECT_EQ(a.sizes(), (std::vector<int64_t>{5, 3}));
  EXPECT_LT(a.abs().max().item<float>(), 1.0f);
  EXPECT_FALSE(sac.on_policy());
}

// the hand-written backward passes of Sac::update_batch give the autograd oracle's update (up to
// float rounding), and the update threads change nothing at all: on both activations the specs
// use (relu: SAC's default; tanh), with a learned and a fixed temperature, with and without
// antithetic rows, uneven halves
TEST_F(RlTest, SacUpdateMatchesTheAutogradOracleAndIgnoresThreads) {
  for (auto act : {nets::Activation::kRelu, nets::Activation::kTanh}) {
    for (bool learn_alpha : {true, false}) {
      for (bool antithetic : {true, false}) {
        SacConfig cfg;
        cfg.hidden = {32, 24};
        cfg.activation = act;
        cfg.learn_alpha = learn_alpha;
        cfg.antithetic = antithetic;
        cfg.mean_log_std_penalty = 0.05;  // large enough for its gradient to matter here
        Sac reference(6, 3, cfg);         // updated by the oracle
        Sac one(6, 3, cfg);
        cfg.update_threads = 2;
        Sac two(6, 3, cfg);
        Sac prepared(6, 3, cfg);  // prepare_update_on first, its passes beside other work
        Sac started(6, 3, cfg);   // start_update_batch, other work, then finish (the train loop)
        for (Sac* s : {&one, &two, &prepared, &started}) {
          nets::hard_update(*s->policy(), *reference.policy());
          nets::hard_update(*s->target_policy(), *reference.target_policy());
          nets::hard_update(*s->critic(), *reference.critic());
          nets::hard_update(*s->target_critic(), *reference.target_critic());
        }
        const std::string where =
            std::string("relu=") + (act == nets::Activation::kRelu ? "1" : "0") +
            " learn_alpha=" + (learn_alpha ? "1" : "0") + " antithetic=" + (antithetic ? "1" : "0");
        ReplayBuffer buf = make_buffer(6, 3, 500);
        for (int u = 0; u < 3; ++u) {
          TransitionBatch batch = buf.sample(65);  // odd: the actor's halves are 32 and 33 states
          Metrics mr = oracle::sac_update(reference, batch, batch.reward);
          Metrics m1 = one.update_batch(batch, batch.reward);
          Metrics m2 = two.update_batch(batch, batch.reward);
          prepared.prepare_update_on(batch);
          // what a reward learner may do meanwhile: read the policy and the temperature
          const double ec = prepared.entropy_coef();
          const at::Tensor lp = prepared.log_prob(batch.obs, batch.act);
          Metrics m3 = prepared.update_batch(batch, batch.reward);
          started.prepare_update_on(batch);
          PendingUpdate pending = started.start_update_batch(batch, batch.reward);
          // the temperature has its new value before the critics' and the actor's steps end
          const double ec_started = started.entropy_coef();
          Metrics m4 = pending.finish();
          EXPECT_EQ(ec_started, one.entropy_coef()) << where;
          EXPECT_EQ(ec_started, started.entropy_coef()) << where;
          EXPECT_THROW(pending.finish(), Error);
          EXPECT_GT(ec, 0);
          EXPECT_EQ(lp.size(0), batch.size());
          for (const auto& kv : mr) {
            EXPECT_EQ(metric(m3, kv.first), metric(m1, kv.first)) << kv.first << " prepared " << where;
            EXPECT_EQ(metric(m4, kv.first), metric(m1, kv.first)) << kv.first << " started " << where;
            EXPECT_NEAR(metric(m1, kv.first), kv.second, 1e-4 * (1 + std::abs(kv.second)))
                << kv.first << " update " << u << " " << where;
            EXPECT_EQ(metric(m1, kv.first), metric(m2, kv.first)) << kv.first << " " << where;
          }
        }
        auto params = [](Sac& s) {
          return at::cat({nets::flat_parameters(*s.policy()), nets::flat_parameters(*s.critic()),
                          nets::flat_parameters(*s.target_policy()),
                          nets::flat_parameters(*s.target_critic()), s.log_alpha().detach()});
        };
        EXPECT_TRUE(at::allclose(params(one), params(reference), 1e-4, 1e-5))
            << where << ": max difference "
            << (params(one) - params(reference)).abs().max().item<double>();
        EXPECT_TRUE(at::equal(params(one), params(two))) << where;
        EXPECT_TRUE(at::equal(params(one), params(prepared))) << where;
        EXPECT_TRUE(at::equal(params(one), params(started))) << where;
        EXPECT_EQ(one.log_alpha().item<double>() != 0.0, learn_alpha) << where;
        // the same random stream was used: the next action draws agree
        const at::Tensor o = at::randn({4, 6});
        EXPECT_TRUE(at::allclose(one.act(o, false), reference.act(o, false), 1e-4, 1e-5)) << where;
      }
    }
  }
  SacConfig bad;
  bad.update_threads = 0;
  EXPECT_THROW(bad.validate(), vild::Error);
}

TEST_F(RlTest, SacSaveLoadGivesIdenticalOutputsAndUpdates) {
  SacConfig cfg;
  cfg.hidden = {16, 16};
  cfg.batch_size = 32;
  Sac a(5, 2, cfg);
  ReplayBuffer buf = make_buffer(5, 2, 300);
  EnvReward r;
  buf.seed(1);
  a.update(buf, r);
  a.update(buf, r);
  cfg.seed = 77;
  Sac b(5, 2, cfg);
  save_load(a, b, "sac_ckpt.pt");
  const at::Tensor obs = at::randn({7, 5});
  EXPECT_TRUE(at::equal(a.act(obs, true), b.act(obs, true)));
  EXPECT_TRUE(at::equal(a.log_alpha(), b.log_alpha()));
  EXPECT_TRUE(at::equal(nets::flat_parameters(*a.target_policy()),
                        nets::flat_parameters(*b.target_policy())));
  const std::string st = buf.rng_state();
  Metrics ma = a.update(buf, r);
  buf.set_rng_state(st);
  Metrics mb = b.update(buf, r);
  for (auto* m : {&ma, &mb}) {  // wall times differ
    m->erase(std::remove_if(m->begin(), m->end(),
                            [](const auto& kv) { return kv.first.rfind("time/", 0) == 0; }),
             m->end());
  }
  EXPECT_EQ(ma, mb);
  EXPECT_TRUE(at::equal(nets::flat_parameters(*a.policy()), nets::flat_parameters(*b.policy())));
  EXPECT_TRUE(at::equal(nets::flat_parameters(*a.critic()), nets::flat_parameters(*b.critic())));
  EXPECT_TRUE(at::equal(nets::flat_parameters(*a.target_critic()),
                        nets::flat_parameters(*b.target_critic())));
  EXPECT_EQ(b.num_updates(), 3);
}

}  // namespace
}  // namespace vild::algo
