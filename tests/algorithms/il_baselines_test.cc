// The IRL baselines (reference_spec §4): each loss's sign and form on tiny tensors against
// hand-computed values, the gradient penalty's interpolations, VAIL's KL and dual step,
// InfoGAIL's posterior loss and reward, learners that rank demonstrations above agent data,
// InfoGAIL's posterior identifying contexts, save/load.
#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <torch/optim/adam.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "tests/test_fixture.h"
#include "algorithms/il/airl.h"
#include "algorithms/il/gail.h"
#include "algorithms/il/infogail.h"
#include "algorithms/il/meirl.h"
#include "algorithms/il/vail.h"
#include "algorithms/rl/factory.h"
#include "algorithms/rl/rl_util.h"
#include "nets/module_utils.h"
#include "nets/reward_net.h"
#include "vild/error.h"
#include "vild/rl_trainer.h"
#include "vild/task_pool.h"

namespace vild::algo {
namespace {

double sp(double x) { return std::log1p(std::exp(x)); }  // softplus

class IlBaselinesTest : public test::SeededTest {};

TEST_F(IlBaselinesTest, MeIrlLossIsMinusTheRealMinusFakeGap) {
  const at::Tensor real = at::tensor({1.0f, 3.0f}), fake = at::tensor({0.5f, 1.5f});
  EXPECT_NEAR(meirl_loss(real, fake).item<double>(), -1.0, 1e-6);
  // raising the real rewards lowers the loss
  EXPECT_LT(meirl_loss(real + 1, fake).item<double>(), meirl_loss(real, fake).item<double>());
}

TEST_F(IlBaselinesTest, GailLossLabelsAndRewardSigns) {
  const at::Tensor fr = at::tensor({2.0f}), ff = at::tensor({-1.0f});
  // real = 1: softplus(2) - 2 + softplus(-1)
  EXPECT_NEAR(gail_loss(fr, ff, false).item<double>(), sp(2) - 2 + sp(-1), 1e-6);
  // bce_negative, real = 0: softplus(2) + softplus(-1) - (-1)
  EXPECT_NEAR(gail_loss(fr, ff, true).item<double>(), sp(2) + sp(-1) + 1, 1e-6);
  EXPECT_NEAR(gail_loss(at::zeros({3}), at::zeros({2}), false).item<double>(), 2 * std::log(2.0), 1e-6);
  // rewards: softplus(f) > 0, increasing; bce_negative log sigmoid(-f) < 0, decreasing
  const at::Tensor f = at::tensor({-3.0f, 0.0f, 3.0f});
  const at::Tensor pos = reward_from_output(f, RewardOutput::kSoftplus);
  const at::Tensor neg = reward_from_output(f, RewardOutput::kLogSigmoidNeg);
  EXPECT_TRUE((pos > 0).all().item<bool>());
  EXPECT_TRUE((neg < 0).all().item<bool>());
  EXPECT_NEAR(pos[1].item<double>(), std::log(2.0), 1e-6);
  EXPECT_NEAR(neg[2].item<double>(), std::log(1.0 / (1.0 + std::exp(3.0))), 1e-6);
  EXPECT_GT(pos[2].item<double>(), pos[0].item<double>());
  EXPECT_LT(neg[2].item<double>(), neg[0].item<double>());
}

TEST_F(IlBaselinesTest, AirlLossIsTwoClassCrossEntropy) {
  const at::Tensor xr = at::tensor({1.0f, 2.0f}), xf = at::tensor({1.0f, 0.5f});
  const at::Tensor lr = at::tensor({0.0f, -1.0f}), lf = at::tensor({-1.0f, 0.0f});
  // row-wise: real class 1 -> logaddexp(lp, x) - x; fake class 0 -> logaddexp(lp, x) - lp
  const double real = 0.5 * ((std::log(1 + std::exp(1.0))) - 1 +
                             (std::log(std::exp(-1.0) + std::exp(2.0)) - 2));
  const double fake = 0.5 * ((std::log(std::exp(-1.0) + std::exp(1.0)) + 1) +
                             std::log(1 + std::exp(0.5)));
  EXPECT_NEAR(airl_loss(xr, xf, lr, lf).item<double>(), real + fake, 1e-6);
  // the same as torch's cross_entropy on the logits [alpha log pi, x]
  const at::Tensor ce = at::cross_entropy_loss(at::stack({lr, xr}, 1), at::ones({2}, at::kLong)) +
                        at::cross_entropy_loss(at::stack({lf, xf}, 1), at::zeros({2}, at::kLong));
  EXPECT_NEAR(airl_loss(xr, xf, lr, lf).item<double>(), ce.item<double>(), 1e-6);
}

TEST_F(IlBaselinesTest, GradientPenaltyInterpolations) {
  // D(x) = 1/2 ||x||^2 has gradient x: real rows of norm 5, fake rows of norm 0
  auto d = [](const at::Tensor& x) { return 0.5 * x.pow(2).sum(1); };
  const at::Tensor real = at::tensor({3.0f, 4.0f, 3.0f, 4.0f}).view({2, 2});
  const at::Tensor fake = at::zeros({3, 2});  // the larger set is subsampled to 2 rows
  at::Generator gen = at::detail::createCPUGenerator(3);
  EXPECT_NEAR(gradient_penalty(d, real, fake, GpMode::kReal, 10, 1, gen).item<double>(), 160, 1e-4);
  EXPECT_NEAR(gradient_penalty(d, real, fake, GpMode::kFake, 10, 1, gen).item<double>(), 10, 1e-5);
  // mix: x^ = alpha real, norm 5 alpha, alpha ~ U(0, 1): penalty = 10 mean (5 alpha - 1)^2
  // (the same draws from a copy of the generator: the fake rows' subsample, then alpha per row)
  at::Generator copy = at::detail::createCPUGenerator(0);
  copy.set_state(gen.get_state());
  at::randperm(3, copy, at::TensorOptions().dtype(at::kLong));
  const at::Tensor alpha = at::rand({2, 1}, copy);
  const double mix = gradient_penalty(d, real, fake, GpMode::kMix, 10, 1, gen).item<double>();
  EXPECT_NEAR(mix, (10 * (5 * alpha - 1).pow(2).mean()).item<double>(), 1e-4);
  // the center: ||grad|| = 5 and center 5 -> 0
  EXPECT_NEAR(gradient_penalty(d, real, fake, GpMode::kReal, 10, 5, gen).item<double>(), 0, 1e-5);
  // lambda 0: exactly 0 without a graph
  EXPECT_EQ(gradient_penalty(d, real, fake, GpMode::kMix, 0, 1, gen).item<double>(), 0.0);
  // the penalty has a graph to the discriminator's parameters
  at::Tensor w = at::ones({2}).requires_grad_(true);
  auto dw = [&w](const at::Tensor& x) { return (x * w).sum(1); };  // grad = w, norm sqrt 2
  const at::Tensor gp = gradient_penalty(dw, real, fake, GpMode::kMix, 1, 1, gen);
  EXPECT_NEAR(gp.item<double>(), std::pow(std::sqrt(2.0) - 1, 2), 1e-6);
  gp.backward();
  ASSERT_TRUE(w.grad().defined());
  // d/dw (||w|| - 1)^2 = 2 (||w|| - 1) w / ||w||
  EXPECT_NEAR(w.grad()[0].item<double>(), 2 * (std::sqrt(2.0) - 1) / std::sqrt(2.0), 1e-5);
}

// penalised_step (the loss's and the penalty's gradients apart, the penalty on a second thread)
// is the optimiser step on their sum, up to float rounding, and the same bits with or without a
// pool and on one or two threads; on relu the penalty leaves the last bias unused, and a zero
// penalty has no graph at all
TEST_F(IlBaselinesTest, PenalisedStepIsTheStepOnTheSumOnAnyThreads) {
  TaskPool one(1), two(2);
  for (auto act : {nets::Activation::kTanh, nets::Activation::kRelu})
    for (double lambda : {10.0, 0.0}) {
      SCOPED_TRACE(nets::to_string(act) + " lambda=" + std::to_string(lambda));
      at::manual_seed(5);
      nets::RewardNet ref(3, 2, std::vector<int64_t>{8, 6}, act, 0.0);
      std::vector<nets::RewardNet> nets_;
      for (int i = 0; i < 3; ++i) {
        nets_.emplace_back(3, 2, std::vector<int64_t>{8, 6}, act, 0.0);
        nets::hard_update(*nets_.back(), *ref);
      }
      const at::Tensor p_init = nets::flat_parameters(*ref).clone();
      auto adam = [](nets::RewardNet& n) {
        return std::make_unique<torch::optim::Adam>(n->parameters(), torch::optim::AdamOptions(0.01));
      };
      auto oref = adam(ref);
      std::vector<std::unique_ptr<torch::optim::Adam>> opts;
      for (auto& n : nets_) opts.push_back(adam(n));
      at::Generator gen = at::detail::createCPUGenerator(7);
      for (int u = 0; u < 3; ++u) {
        const at::Tensor xr = at::randn({16, 5}, gen), xf = at::randn({16, 5}, gen);
        const at::Tensor xh = gradient_penalty_rows(xr, xf, GpMode::kMix, lambda, gen);
        auto loss_of = [&](nets::RewardNet& n) {
          return [&n, &xr, &xf] { return n->logits(xf).mean() - n->logits(xr).mean(); };
        };
        auto pen_of = [&](nets::RewardNet& n) {
          return [&n, &xh, lambda] {
            return gradient_penalty_at([&n](const at::Tensor& x) { return n->forward(x); }, xh, lambda, 1.0);
          };
        };
        const at::Tensor sum = loss_of(ref)() + pen_of(ref)();
        optimizer_step(*oref, sum);
        const PenalisedStep s0 = penalised_step(*opts[0], loss_of(nets_[0]), pen_of(nets_[0]), nullptr);
        const PenalisedStep s1 = penalised_step(*opts[1], loss_of(nets_[1]), pen_of(nets_[1]), &one);
        const PenalisedStep s2 = penalised_step(*opts[2], loss_of(nets_[2]), pen_of(nets_[2]), &two);
        EXPECT_NEAR((s0.loss + s0.penalty).item<double>(), sum.item<double>(), 1e-5);
        EXPECT_EQ(s0.penalty.item<double>() == 0.0, lambda == 0.0);
        for (const PenalisedStep* s : {&s1, &s2}) {
          EXPECT_EQ(s->loss.item<double>(), s0.loss.item<double>());
          EXPECT_EQ(s->penalty.item<double>(), s0.penalty.item<double>());
        }
      }
      const at::Tensor p_ref = nets::flat_parameters(*ref), p0 = nets::flat_parameters(*nets_[0]);
      EXPECT_TRUE(at::allclose(p0, p_ref, 1e-5, 1e-6)) << (p0 - p_ref).abs().max().item<double>();
      EXPECT_GT((p0 - p_init).abs().max().item<double>(), 1e-3);  // the steps did move them
      for (int i : {1, 2}) EXPECT_TRUE(nets::flat_parameters(*nets_[i]).equal(p0)) << "pool " << i;
    }
}

TEST_F(IlBaselinesTest, VailKlReferenceAndCorrectForms) {
  // one row, z = 2: mu = (1, 0), log sigma = (0, ln 2)
  const at::Tensor mu = at::tensor({1.0f, 0.0f}).view({1, 2});
  const at::Tensor ls = at::tensor({0.0f, static_cast<float>(std::log(2.0))}).view({1, 2});
  // reference: 1/2 (-ls + exp(ls) + mu^2 - 1) summed: 0.5 + 0.5 (1 - ln 2)
  EXPECT_NEAR(vail_kl(mu, ls, true).item<double>(), 0.5 + 0.5 * (1 - std::log(2.0)), 1e-6);
  // correct: -ln sigma + (sigma^2 + mu^2)/2 - 1/2: 0.5 + (-ln 2 + 2 - 0.5)
  EXPECT_NEAR(vail_kl(mu, ls, false).item<double>(), 0.5 + 1.5 - std::log(2.0), 1e-6);
  // both vanish at the prior; the mean is over rows
  EXPECT_NEAR(vail_kl(at::zeros({3, 4}), at::zeros({3, 4}), true).item<double>(), 0, 1e-7);
  EXPECT_NEAR(vail_kl(at::zeros({3, 4}), at::zeros({3, 4}), false).item<double>(), 0, 1e-7);
  const at::Tensor mu2 = at::cat({mu, at::zeros({1, 2})}, 0), ls2 = at::cat({ls, at::zeros({1, 2})}, 0);
  EXPECT_NEAR(vail_kl(mu2, ls2, false).item<double>(), 0.5 * (2 - std::log(2.0)), 1e-6);
}

TEST_F(IlBaselinesTest, VailLossAndBetaUpdate) {
  const at::Tensor fr = at::tensor({2.0f}), ff = at::tensor({-1.0f});
  const at::Tensor kl = at::tensor(0.9f);
  EXPECT_NEAR(vail_loss(fr, ff, kl, 0.0, 0.5, false).item<double>(),
              gail_loss(fr, ff, false).item<double>(), 1e-6);
  EXPECT_NEAR(vail_loss(fr, ff, kl, 2.0, 0.5, false).item<double>(),
              gail_loss(fr, ff, false).item<double>() + 2.0 * 0.4, 1e-6);
  EXPECT_NEAR(vail_beta_update(0.0, 1.5, 0.5, 1e-5), 1e-5, 1e-12);
  EXPECT_NEAR(vail_beta_update(1e-3, 0.3, 0.5, 1e-5), 1e-3 - 2e-6, 1e-12);
  EXPECT_EQ(vail_beta_update(0.0, 0.3, 0.5, 1e-5), 0.0);  // clamped at 0
}

TEST_F(IlBaselinesTest, InfoGailPosteriorLossAndReward) {
  const at::Tensor logits = at::tensor({0.0f, 0.0f, static_cast<float>(std::log(3.0)), 0.0f}).view({2, 2});
  const at::Tensor c = at::tensor({0, 1}, at::kLong);
  // -log 0.5 and -log 0.25
  EXPECT_NEAR(infogail_posterior_loss(logits, c).item<double>(), 0.5 * (std::log(2.0) + std::log(4.0)), 1e-6);
  EXPECT_NEAR(infogail_posterior_loss(logits, c).item<double>(),
              at::cross_entropy_loss(logits, c).item<double>(), 1e-6);
  const at::Tensor r = infogail_reward(at::tensor({1.0f, 2.0f}), logits, c, 0.1);
  EXPECT_NEAR(r[0].item<double>(), 1 + 0.1 * std::log(0.5), 1e-6);
  EXPECT_NEAR(r[1].item<double>(), 2 + 0.1 * std::log(0.25), 1e-6);
  const at::Tensor oh = one_hot_contexts(at::tensor({2, 0}, at::kLong), 3);
  EXPECT_TRUE(oh.equal(at::tensor({0.0f, 0.0f, 1.0f, 1.0f, 0.0f, 0.0f}).view({2, 3})));
}

// ---- learners on synthetic data ----

// K demonstrators whose action is +0.8 in every dim; states ~ N(0, 1)
DemoTensors synthetic_demos(int64_t n = 400, int64_t ds = 3, int64_t da = 2, int64_t k = 4) {
  DemoTensors d;
  d.states = at::randn({n, ds});
  d.actions = at::full({n, da}, 0.8f);
  d.ids = at::arange(n, at::kLong).floor_divide(n / k);
  d.num_demonstrators = k;
  for (int64_t j = 0; j < k; ++j) {
    std::vector<int64_t> rows;
    for (int64_t i = j * (n / k); i < (j + 1) * (n / k); ++i) rows.push_back(i);
    d.demonstrator_rows.push_back(rows);
    d.true_cov.push_back(0.01);
    d.noise_models.push_back("normal");
  }
  return d;
}

// agent rows: states ~ N(0, 1), actions -0.8 (or c-dependent for InfoGAIL)
TransitionBatch agent_batch(int64_t n, int64_t ds, int64_t da, int64_t k = 0) {
  TransitionBatch b;
  at::Tensor s = at::randn({n, ds});
  b.act = at::full({n, da}, -0.8f);
  if (k > 0) {
    b.ids = at::randint(k, {n}, at::kLong);
    // the action reveals the context: a = -0.8 + 0.4 c in the first dim
    b.act.select(1, 0).copy_(-0.8f + 0.4f * b.ids.to(at::kFloat));
    s = at::cat({s, one_hot_contexts(b.ids, k)}, 1);
  }
  b.obs = s;
  b.next_obs = s;
  b.reward = at::zeros({n});
  b.terminated = at::zeros({n});
  b.truncated = at::zeros({n});
  return b;
}

IlCommonConfig small_common() {
  IlCommonConfig c;
  c.hidden = {32, 32};
  c.batch_size = 64;
  c.lr = 3e-3;
  c.seed = 5;
  return c;
}

std::unique_ptr<RlTrainer> trpo(int obs_dim, int act_dim) {
  RlConfigs cfg;
  return make_rl_trainer("trpo", obs_dim, act_dim, cfg, 1, false);
}

template <class L>
void expect_ranks_demos_above_agent(L& learner, RlTrainer& trainer, const char* prefix,
                                    int steps = 150) {
  const TransitionBatch fake = agent_batch(128, 3, 2);
  Metrics m;
  for (int i = 0; i < steps; ++i) m = learner.update(fake, trainer, i);
  ASSERT_FALSE(m.empty());
  EXPECT_EQ(m[0].first.rfind(prefix, 0), 0u) << m[0].first;
  for (const auto& kv : m) EXPECT_TRUE(std::isfinite(kv.second)) << kv.first;
  TransitionBatch real = fake;
  real.act = at::full({128, 2}, 0.8f);
  const double r_real = learner.reward(real).mean().template item<double>();
  const double r_fake = learner.reward(fake).mean().template item<double>();
  EXPECT_GT(r_real, r_fake + 0.5) << prefix;
  EXPECT_EQ(learner.reward(fake).sizes(), at::IntArrayRef({128}));
}

TEST_F(IlBaselinesTest, EveryLearnerRanksDemonstrationsAboveAgentData) {
  auto trainer = trpo(3, 2);
  {
    MeIrl l(synthetic_demos(), {}, small_common(), "trpo", "Pendulum-v0");
    expect_ranks_demos_above_agent(l, *trainer, "meirl/");
    // the bounded reward stays in (0, 5)
    const at::Tensor r = l.reward(agent_batch(64, 3, 2));
    EXPECT_TRUE(((r > 0) & (r < 5)).all().item<bool>());
  }
  {
    Gail l(synthetic_demos(), {}, small_common(), "trpo", "Pendulum-v0");
    expect_ranks_demos_above_agent(l, *trainer, "gail/");
    EXPECT_TRUE((l.reward(agent_batch(64, 3, 2)) > 0).all().item<bool>());
  }
  {
    IlCommonConfig c = small_common();
    c.bce_negative = 1;
    Gail l(synthetic_demos(), {}, c, "trpo", "Pendulum-v0");
    expect_ranks_demos_above_agent(l, *trainer, "gail/");
    EXPECT_TRUE((l.reward(agent_batch(64, 3, 2)) < 0).all().item<bool>());
  }
  {
    Airl l(synthetic_demos(), {}, small_common(), "trpo", "Pendulum-v0");
    expect_ranks_demos_above_agent(l, *trainer, "airl/");
  }
  {
    Vail l(synthetic_demos(), {}, small_common(), "trpo", "Pendulum-v0");
    expect_ranks_demos_above_agent(l, *trainer, "vail/");
  }
  {
    InfoGailConfig ic;
    ic.loss = "linear";
    InfoGail l(synthetic_demos(), ic, small_common(), "trpo", "Pendulum-v0");
    EXPECT_EQ(l.context_dim(), 4);  // K = the number of demonstrators
    auto t4 = trpo(3 + 4, 2);
    const TransitionBatch fake = agent_batch(128, 3, 2, 4);
    for (int i = 0; i < 150; ++i) l.update(fake, *t4, i);
    TransitionBatch real = fake;
    real.act = at::full({128, 2}, 0.8f);
    EXPECT_GT(l.reward(real).mean().item<double>(), l.reward(fake).mean().item<double>() + 0.5);
  }
}

TEST_F(IlBaselinesTest, VailBetaFollowsTheDualStep) {
  VailConfig vc;
  vc.beta_step = 0.1;  // visible steps
  Vail l(synthetic_demos(), vc, small_common(), "trpo", "Pendulum-v0");
  auto trainer = trpo(3, 2);
  const TransitionBatch fake = agent_batch(128, 3, 2);
  EXPECT_EQ(l.beta(), 0.0);
  double beta = 0.0;
  for (int i = 0; i < 5; ++i) {
    const Metrics m = l.update(fake, *trainer, i);
    double kl = NAN;
    for (const auto& kv : m)
      if (kv.first == "vail/kl") kl = kv.second;
    ASSERT_TRUE(std::isfinite(kl));
    beta = std::max(0.0, beta + 0.1 * (kl - 0.5));
    EXPECT_NEAR(l.beta(), beta, 1e-9) << i;
  }
  EXPECT_EQ(l.progress_columns(), std::vector<std::string>{"vail_beta"});
  EXPECT_NEAR(l.progress_values()[0], beta, 1e-12);
}

TEST_F(IlBaselinesTest, InfoGailPosteriorIdentifiesContexts) {
  InfoGailConfig ic;
  InfoGail l(synthetic_demos(), ic, small_common(), "trpo", "Pendulum-v0");
  auto trainer = trpo(3 + 4, 2);
  const TransitionBatch fake = agent_batch(256, 3, 2, 4);
  Metrics first, last;
  for (int i = 0; i < 300; ++i) {
    last = l.update(fake, *trainer, i);
    if (i == 0) first = last;
  }
  auto get = [](const Metrics& m, const char* k) {
    for (const auto& kv : m)
      if (kv.first == k) return kv.second;
    return std::nan("");
  };
  EXPECT_NEAR(get(first, "infogail/posterior_loss"), std::log(4.0), 0.1);  // uniform at start
  EXPECT_LT(get(last, "infogail/posterior_loss"), 0.3);
  EXPECT_GT(get(last, "infogail/posterior_acc"), 0.95);
  // contexts come from ids, or from the one-hot columns without ids
  TransitionBatch no_ids = fake;
  no_ids.ids = at::Tensor();
  EXPECT_TRUE(l.contexts_of(no_ids).equal(fake.ids));
  // the info term raises the reward of the true context
  TransitionBatch wrong = fake;
  wrong.ids = (fake.ids + 1).remainder(4);
  EXPECT_GT(l.reward(fake).mean().item<double>(), l.reward(wrong).mean().item<double>() + 0.1 * 1.0);
}

TEST_F(IlBaselinesTest, AirlReferenceLogProbUnderSac) {
  RlConfigs cfg;
  auto sac = make_rl_trainer("sac", 3, 2, cfg, 1, false);
  const at::Tensor s = at::randn({5, 3}), a = at::rand({5, 2}) * 1.6 - 0.8;
  const at::Tensor correct = policy_log_prob(*sac, s, a, false);
  const at::Tensor reference = policy_log_prob(*sac, s, a, true);
  // the squashed density: log N(atanh a) - sum log(1 - a^2 + 1e-8) (spec §0.2)
  const auto p = dynamic_cast<Sac&>(*sac).policy()->forward(s);
  const at::Tensor raw = at::atanh(a), z = (raw - p.mean) / at::exp(p.log_std);
  const at::Tensor by_hand = (-0.5 * z.pow(2) - p.log_std - 0.5 * std::log(2 * M_PI)).sum(1) -
                             at::log(1 - a.pow(2) + 1e-8).sum(1);
  EXPECT_TRUE(correct.allclose(by_hand, 1e-4, 1e-4)) << correct << by_hand;
  EXPECT_FALSE(correct.allclose(reference, 1e-3, 1e-3));
  // TRPO's policy is unsquashed: both forms agree
  auto t = trpo(3, 2);
  EXPECT_TRUE(policy_log_prob(*t, s, a, true).allclose(policy_log_prob(*t, s, a, false)));
  // and the learner runs with either
  AirlConfig ac;
  ac.reference_log_prob = true;
  Airl l(synthetic_demos(), ac, small_common(), "sac", "Pendulum-v0");
  const Metrics m = l.update(agent_batch(64, 3, 2), *sac, 0);
  for (const auto& kv : m) EXPECT_TRUE(std::isfinite(kv.second)) << kv.first;
}

TEST_F(IlBaselinesTest, SaveLoadRestoresRewards) {
  auto trpo32 = trpo(3, 2);
  const TransitionBatch fake32 = agent_batch(64, 3, 2);
  auto roundtrip = [&](DiscriminatorLearner& a, DiscriminatorLearner& b,
                       const TransitionBatch& fake, RlTrainer& trainer_ref) {
    RlTrainer* trainer = &trainer_ref;
    ASSERT_FALSE(a.reward(fake).equal(b.reward(fake))) << a.name() << ": same init, nothing to test";
    for (int i = 0; i < 5; ++i) a.update(fake, *trainer, i);
    torch::serialize::OutputArchive out;
    a.save(out);
    std::stringstream ss;
    out.save_to(ss);
    torch::serialize::InputArchive in;
    in.load_from(ss);
    b.load(in);
    EXPECT_TRUE(a.reward(fake).equal(b.reward(fake))) << a.name();
    // the same next update (rng and optimiser state restored)
    const Metrics ma = a.update(fake, *trainer, 5), mb = b.update(fake, *trainer, 5);
    ASSERT_EQ(ma.size(), mb.size());
    for (size_t i = 0; i < ma.size(); ++i) EXPECT_DOUBLE_EQ(ma[i].second, mb[i].second) << ma[i].first;
  };
  IlCommonConfig c2 = small_common();
  c2.seed = 99;
  const DemoTensors d = synthetic_demos();  // the same demonstrations for both
  {
    MeIrl a(d, {}, small_common(), "trpo", "x"), b(d, {}, c2, "trpo", "x");
    roundtrip(a, b, fake32, *trpo32);
  }
  {
    Vail a(d, {}, small_common(), "trpo", "x"), b(d, {}, c2, "trpo", "x");
    roundtrip(a, b, fake32, *trpo32);
    EXPECT_EQ(a.beta(), b.beta());
  }
  {
    Gail a(d, {}, small_common(), "trpo", "x"), b(d, {}, c2, "trpo", "x");
    roundtrip(a, b, fake32, *trpo32);
  }
  {
    Airl a(d, {}, small_common(), "trpo", "x"), b(d, {}, c2, "trpo", "x");
    roundtrip(a, b, fake32, *trpo32);
  }
  {
    // the posterior q(c | s, a) too: the next update's posterior loss is in the metrics
    auto t4 = trpo(3 + 4, 2);
    const TransitionBatch fake4 = agent_batch(64, 3, 2, 4);
    InfoGail a(d, {}, small_common(), "trpo", "x"), b(d, {}, c2, "trpo", "x");
    roundtrip(a, b, fake4, *t4);
  }
}

TEST_F(IlBaselinesTest, PrintsOneUpdateTimePerMethod) {
  // a benchmark figure, not an assertion: HalfCheetah sizes (17, 6), hidden (100, 100), 256 demo
  // rows, the on-policy 1000-row agent batch, GP on
  IlCommonConfig c;
  c.seed = 1;
  auto trainer = trpo(17, 6);
  auto t10 = trpo(17 + 10, 6);
  auto time_it = [&](DiscriminatorLearner& l, RlTrainer& t, const TransitionBatch& b) {
    l.update(b, t, 0);
    const at::Tensor before = l.reward(b);
    const int reps = 10;
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < reps; ++i) l.update(b, t, i);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / reps;
    std::printf("[ il bench ] %-9s one update: %.2f ms\n", l.name().c_str(), ms);
    // the timed updates did train: the reward of the batch moved
    EXPECT_FALSE(at::allclose(l.reward(b), before)) << l.name();
  };
  const TransitionBatch b = agent_batch(1000, 17, 6), b10 = agent_batch(1000, 17, 6, 10);
  DemoTensors d = synthetic_demos(2000, 17, 6, 10);
  MeIrl m(d, {}, c, "trpo", "HalfCheetah-v2");
  time_it(m, *trainer, b);
  Gail g(d, {}, c, "trpo", "HalfCheetah-v2");
  time_it(g, *trainer, b);
  Airl a(d, {}, c, "trpo", "HalfCheetah-v2");
  time_it(a, *trainer, b);
  Vail v(d, {}, c, "trpo", "HalfCheetah-v2");
  time_it(v, *trainer, b);
  InfoGail ig(d, {}, c, "trpo", "HalfCheetah-v2");
  time_it(ig, *t10, b10);
}

TEST_F(IlBaselinesTest, BadConfigsAreRejected) {
  VailConfig vc;
  vc.kl = "bogus";
  EXPECT_THROW(Vail(synthetic_demos(), vc, small_common(), "trpo", "x"), Error);
  InfoGailConfig ic;
  ic.loss = "bogus";
  EXPECT_THROW(InfoGail(synthetic_demos(), ic, small_common(), "trpo", "x"), Error);
  auto trainer = trpo(3, 2);
  Gail g(synthetic_demos(), {}, small_common(), "trpo", "x");
  EXPECT_THROW(g.update(agent_batch(8, 4, 2), *trainer, 0), Error);  // wrong obs dim
}

}  // namespace
}  // namespace vild::algo
