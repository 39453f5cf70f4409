#include "tests/test_fixture.h"
#include "nets/gaussian_policy.h"

#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Context.h>
#include <ATen/Functions.h>
#include <ATen/Parallel.h>
#include <ATen/TensorOperators.h>
#include <ATen/core/Generator.h>
#include <c10/core/GradMode.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "nets/gaussian.h"
#include "nets/tanh_gaussian_policy.h"
#include "vild/error.h"

namespace vild::nets {
namespace {

class GaussianPolicyTest : public test::SeededTest {};

// closed form in double, element by element
double log_normal(const at::Tensor& x, const at::Tensor& mu, const at::Tensor& log_std) {
  auto xd = x.to(at::kDouble), md = mu.to(at::kDouble), ld = log_std.to(at::kDouble);
  double s = 0;
  for (int64_t d = 0; d < x.size(0); ++d) {
    const double sig = std::exp(ld[d].item<double>());
    const double z = (xd[d].item<double>() - md[d].item<double>()) / sig;
    s += -0.5 * z * z - 0.5 * std::log(2 * M_PI) - std::log(sig);
  }
  return s;
}

std::vector<std::string> names(const torch::nn::Module& m) {
  std::vector<std::string> out;
  for (const auto& kv : m.named_parameters()) out.push_back(kv.key());
  return out;
}

// ---- structure ----

TEST_F(GaussianPolicyTest, FreeStdParameterOrderPutsLogStdFirst) {
  GaussianPolicy p(GaussianPolicyOptions(5, 2).hidden({4, 3}));
  EXPECT_EQ(names(*p), (std::vector<std::string>{"log_std", "trunk.l0.weight", "trunk.l0.bias",
                                                 "trunk.l1.weight", "trunk.l1.bias",
                                                 "mean_head.weight", "mean_head.bias"}));
  EXPECT_EQ(p->parameters()[0].sizes(), (std::vector<int64_t>{1, 2}));
  EXPECT_FALSE(p->log_std_head());
  EXPECT_EQ(p->hidden_layers().size(), 2u);
}

TEST_F(GaussianPolicyTest, StateDependentParameterOrder) {
  GaussianPolicy p(GaussianPolicyOptions(5, 2).hidden({4}).std_mode(StdMode::kStateDependent));
  EXPECT_EQ(names(*p), (std::vector<std::string>{"trunk.l0.weight", "trunk.l0.bias",
                                                 "mean_head.weight", "mean_head.bias",
                                                 "log_std_head.weight", "log_std_head.bias"}));
  EXPECT_FALSE(p->log_std_parameter().defined());
  EXPECT_TRUE(at::equal(p->log_std_head()->bias, at::zeros({2})));
}

TEST_F(GaussianPolicyTest, OutputShapesAndHeadInit) {
  for (auto mode : {StdMode::kFree, StdMode::kStateDependent}) {
    GaussianPolicy p(GaussianPolicyOptions(17, 6).std_mode(mode).log_std_init(-0.5));
    at::Tensor obs = at::randn({9, 17});
    auto params = p->forward(obs);
    EXPECT_EQ(params.mean.sizes(), (std::vector<int64_t>{9, 6}));
    EXPECT_EQ(params.log_std.sizes(), (std::vector<int64_t>{9, 6}));
    auto s = p->sample(obs);
    EXPECT_EQ(s.action.sizes(), (std::vector<int64_t>{9, 6}));
    EXPECT_EQ(s.log_prob.sizes(), (std::vector<int64_t>{9}));
    EXPECT_EQ(p->log_prob(obs, s.action).sizes(), (std::vector<int64_t>{9}));
    EXPECT_EQ(p->entropy(obs).sizes(), (std::vector<int64_t>{9}));
    EXPECT_TRUE(at::equal(p->mean_head()->bias, at::zeros({6})));
    if (mode == StdMode::kFree) {
      EXPECT_TRUE(at::allclose(params.log_std, at::full({9, 6}, -0.5)));
    } else {
      // 0.1-scaled zero-bias head: log sigma starts near 0
      EXPECT_LT(params.log_std.abs().max().item<float>(), 0.5f);
    }
  }
}

// ---- distribution ----

TEST_F(GaussianPolicyTest, MeanIsTanhBoundedAndLogStdClamped) {
  GaussianPolicy p(GaussianPolicyOptions(3, 2).hidden({8}));
  {
    c10::NoGradGuard g;
    p->mean_head()->weight.fill_(50.0);
    p->log_std_parameter().copy_(at::tensor({5.0f, -30.0f}).view({1, 2}));
  }
  auto params = p->forward(at::randn({16, 3}) * 10);
  EXPECT_LE(params.mean.abs().max().item<float>(), 1.0f);
  EXPECT_FLOAT_EQ(params.log_std[0][0].item<float>(), 2.0f);
  EXPECT_FLOAT_EQ(params.log_std[0][1].item<float>(), -20.0f);
  EXPECT_TRUE(at::equal(p->greedy_action(at::ones({1, 3})), p->forward(at::ones({1, 3})).mean));
}

TEST_F(GaussianPolicyTest, LogProbMatchesClosedForm) {
  for (auto mode : {StdMode::kFree, StdMode::kStateDependent}) {
    GaussianPolicy p(GaussianPolicyOptions(4, 3).hidden({8}).std_mode(mode).log_std_init(0.3));
    at::Tensor obs = at::randn({5, 4}), act = at::randn({5, 3}) * 2;
    at::Tensor lp = p->log_prob(obs, act);
    auto params = p->forward(obs);
    for (int64_t i = 0; i < 5; ++i) {
      EXPECT_NEAR(lp[i].item<double>(), log_normal(act[i], params.mean[i], params.log_std[i]),
                  1e-5);
    }
    // the sample's own log-prob equals the density at the sampled action
    auto s = p->sample(obs);
    EXPECT_TRUE(at::allclose(s.log_prob, p->log_prob(obs, s.action), 1e-5, 1e-5));
  }
}

TEST_F(GaussianPolicyTest, EntropyClosedFormAndMonteCarlo) {
  GaussianPolicy p(GaussianPolicyOptions(2, 3).hidden({4}).log_std_init(0.0));
  {
    c10::NoGradGuard g;
    p->log_std_parameter().copy_(at::tensor({0.1f, -0.4f, 0.7f}).view({1, 3}));
  }
  const double expect = 3 * (0.5 + 0.5 * std::log(2 * M_PI)) + (0.1 - 0.4 + 0.7);
  EXPECT_NEAR(p->entropy().item<double>(), expect, 1e-5);
  EXPECT_EQ(p->entropy().dim(), 0);
  // Monte Carlo: H = -E[log p]
  at::Tensor obs = at::zeros({20000, 2});
  c10::NoGradGuard g;
  EXPECT_NEAR(-p->sample(obs).log_prob.mean().item<double>(), expect, 0.05);
  GaussianPolicy sd(GaussianPolicyOptions(2, 3).std_mode(StdMode::kStateDependent));
  EXPECT_THROW(sd->entropy(), vild::Error);
}

TEST_F(GaussianPolicyTest, AntitheticSampleFullMirrorsNoise) {
  GaussianPolicy p(GaussianPolicyOptions(4, 2).hidden({8}).log_std_init(-0.2));
  at::Tensor obs = at::randn({6, 4});
  auto s = p->sample_full(obs, true);
  EXPECT_EQ(s.action.sizes(), (std::vector<int64_t>{12, 2}));
  EXPECT_EQ(s.log_prob.sizes(), (std::vector<int64_t>{12}));
  EXPECT_EQ(s.mean.sizes(), (std::vector<int64_t>{6, 2}));
  EXPECT_TRUE(at::allclose(s.raw.narrow(0, 0, 6) + s.raw.narrow(0, 6, 6), 2 * s.mean, 1e-5, 1e-5));
  EXPECT_TRUE(at::allclose(s.log_prob, p->log_prob(at::cat({obs, obs}), s.raw), 1e-5, 1e-5));
  EXPECT_EQ(p->sample_full(obs, false).action.size(0), 6);
}

TEST_F(GaussianPolicyTest, GeneratorMakesSamplesReproducible) {
  GaussianPolicy p(GaussianPolicyOptions(4, 2).hidden({8}));
  at::Tensor obs = at::randn({3, 4});
  auto g1 = at::make_generator<at::CPUGeneratorImpl>(7);
  auto g2 = at::make_generator<at::CPUGeneratorImpl>(7);
  EXPECT_TRUE(at::equal(p->sample(obs, g1).action, p->sample(obs, g2).action));
}

// the env-step fast path draws the same action as sample() from the same generator state,
// for both std parametrisations and the squashed policy, and leaves the generator in step
TEST_F(GaussianPolicyTest, SampleActionEqualsSample) {
  for (StdMode mode : {StdMode::kFree, StdMode::kStateDependent}) {
    GaussianPolicy p(GaussianPolicyOptions(4, 3).hidden({8, 5}).std_mode(mode).log_std_init(-0.7));
    at::Tensor obs = at::randn({6, 4});
    auto g1 = at::make_generator<at::CPUGeneratorImpl>(11);
    auto g2 = at::make_generator<at::CPUGeneratorImpl>(11);
    c10::NoGradGuard no_grad;
    for (int k = 0; k < 3; ++k) {
      EXPECT_TRUE(at::equal(p->sample(obs, g1).action, p->sample_action(obs, g2)));
    }
  }
  TanhGaussianPolicy t(tanh_gaussian_options(4, 2).hidden({8}));
  at::Tensor obs = at::randn({5, 4});
  auto g1 = at::make_generator<at::CPUGeneratorImpl>(3);
  auto g2 = at::make_generator<at::CPUGeneratorImpl>(3);
  c10::NoGradGuard no_grad;
  for (int k = 0; k < 3; ++k) {
    EXPECT_TRUE(at::equal(t->sample(obs, g1).action, t->sample_action(obs, g2)));
  }
}

TEST_F(GaussianPolicyTest, SampleGradientsFlowToAllParameters) {
  GaussianPolicy p(GaussianPolicyOptions(4, 2).hidden({8}).std_mode(StdMode::kStateDependent));
  auto s = p->sample(at::randn({5, 4}));
  (s.action.sum() + s.log_prob.sum()).backward();
  for (const auto& q : p->parameters()) {
    ASSERT_TRUE(q.grad().defined());
  }
}

TEST_F(GaussianPolicyTest, EnsembleLogProbMatchesEachMemberWithItsGradients) {
  // oracle: each member's own log_prob and its gradient from its own backward
  for (Activation act : {Activation::kTanh, Activation::kRelu}) {
    std::vector<GaussianPolicy> members;
    for (int k = 0; k < 3; ++k) {
      members.push_back(GaussianPolicy(GaussianPolicyOptions(4, 2).hidden({8, 6}).activation(act)));
      c10::NoGradGuard no_grad;
      members.back()->log_std_parameter().uniform_(-0.5, 0.5);  // distinct per member
    }
    const at::Tensor obs = at::randn({7, 4}), a = at::randn({7, 2});
    const at::Tensor weights = at::rand({3, 7});  // a different loss weight per member and row
    const at::Tensor lp = ensemble_log_prob(members, obs, a);
    ASSERT_EQ(lp.sizes(), (std::vector<int64_t>{3, 7}));
    for (auto& m : members) m->zero_grad();
    (weights * lp).sum().backward();
    std::vector<std::vector<at::Tensor>> grads;
    for (auto& m : members) {
      grads.emplace_back();
      for (const auto& q : m->parameters()) grads.back().push_back(q.grad().clone());
    }
    for (size_t k = 0; k < members.size(); ++k) {
      members[k]->zero_grad();
      const at::Tensor own = members[k]->log_prob(obs, a);
      EXPECT_TRUE(lp[static_cast<int64_t>(k)].allclose(own, 1e-5, 1e-5)) << k;
      (weights[static_cast<int64_t>(k)] * own).sum().backward();
      const auto params = members[k]->parameters();
      ASSERT_EQ(params.size(), grads[k].size());
      for (size_t i = 0; i < params.size(); ++i)
        EXPECT_TRUE(params[i].grad().allclose(grads[k][i], 1e-5, 1e-5)) << k << " " << i;
    }
  }
  std::vector<GaussianPolicy> mixed = {GaussianPolicy(GaussianPolicyOptions(4, 2).hidden({8})),
                                       GaussianPolicy(GaussianPolicyOptions(4, 2).hidden({6}))};
  EXPECT_THROW(ensemble_log_prob(mixed, at::randn({3, 4}), at::randn({3, 2})), Error);
  std::vector<GaussianPolicy> none;
  EXPECT_THROW(ensemble_log_prob(none, at::randn({3, 4}), at::randn({3, 2})), Error);
}

}  // namespace
}  // namespace vild::nets
