// RIL-Co and UID (algorithms/il/rilco.h, uid.h): the AP loss, the pseudo-negative selection, the
// mixed risk and the reward on tiny tensors against hand-computed values; UID's PU risk with and
// without the non-negative correction; both learners on synthetic data (ranking, which net picks
// each net's pseudo-negatives, which net gives the reward, the split), save/load.
#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "algorithms/il/rilco.h"
#include "algorithms/il/uid.h"
#include "algorithms/rl/factory.h"
#include "tests/test_fixture.h"
#include "vild/error.h"
#include "vild/rl_trainer.h"

namespace vild::algo {
namespace {

double sp(double x) { return std::log1p(std::exp(x)); }              // softplus
double logsig(double x) { return -sp(-x); }                          // log sigmoid
double sig(double x) { return 1.0 / (1.0 + std::exp(-x)); }
// the AP loss by hand: 1/2 log s(z) / (log s(z) + log s(-z)) + 1/2 s(-z)
double ap(double z) { return 0.5 * logsig(z) / (logsig(z) + logsig(-z)) + 0.5 * sig(-z); }

class RilcoUidTest : public test::SeededTest {};

TEST_F(RilcoUidTest, ApLossValuesAndSymmetry) {
  const at::Tensor z = at::tensor({-3.0, -1.0, 0.0, 0.5, 2.0}, at::kDouble);
  const at::Tensor l = rilco_margin_loss(z, "ap");
  const std::vector<double> zs = {-3.0, -1.0, 0.0, 0.5, 2.0};
  for (size_t i = 0; i < zs.size(); ++i) EXPECT_NEAR(l[i].item<double>(), ap(zs[i]), 1e-12) << zs[i];
  EXPECT_NEAR(l[2].item<double>(), 0.5, 1e-12);        // l(0) = 1/2 (1/2) + 1/2 (1/2)
  EXPECT_NEAR(l[4].item<double>(), 0.0877595, 1e-6);   // l(2) worked by hand
  // symmetric: l(z) + l(-z) = 1 (the logistic loss is not)
  EXPECT_TRUE((l + rilco_margin_loss(-z, "ap")).allclose(at::ones({5}, at::kDouble), 1e-12, 1e-12));
  const at::Tensor lg = rilco_margin_loss(z, "logistic");
  EXPECT_NEAR(lg[4].item<double>(), sp(-2.0), 1e-12);
  EXPECT_FALSE((lg + rilco_margin_loss(-z, "logistic")).allclose(at::ones({5}, at::kDouble)));
  EXPECT_THROW(rilco_margin_loss(z, "hinge"), Error);
}

TEST_F(RilcoUidTest, PseudoNegativesAreTheOtherNetsLowestNegativeScores) {
  const at::Tensor g = at::tensor({0.5f, -2.0f, -0.1f, -3.0f, 1.0f, -1.0f});
  // g < 0 at rows 1, 2, 3, 5; ascending: 3 (-3), 1 (-2), 5 (-1), 2 (-0.1)
  EXPECT_TRUE(rilco_select_pseudo_negatives(g, 3).equal(at::tensor({3, 1, 5}, at::kLong)));
  EXPECT_TRUE(rilco_select_pseudo_negatives(g, 10).equal(at::tensor({3, 1, 5, 2}, at::kLong)));
  // fewer than two negatives: none (the authors' index.size(0) > 1)
  EXPECT_EQ(rilco_select_pseudo_negatives(at::tensor({1.0f, -1.0f, 2.0f}), 5).numel(), 0);
  EXPECT_EQ(rilco_select_pseudo_negatives(at::tensor({1.0f, 2.0f}), 5).numel(), 0);
  EXPECT_TRUE(rilco_select_pseudo_negatives(at::tensor({-1.0f, -4.0f}), 5).equal(at::tensor({1, 0}, at::kLong)));
}

TEST_F(RilcoUidTest, RilcoLossMixesAgentAndPseudoNegatives) {
  const at::Tensor ge = at::tensor({2.0}, at::kDouble), ga = at::tensor({-1.0, 0.0}, at::kDouble);
  const at::Tensor gp = at::tensor({1.0}, at::kDouble);
  // expert rows labelled +1: l(g); agent and pseudo rows labelled -1: l(-g)
  const double agent = 0.5 * (ap(1.0) + ap(0.0)), pseudo = ap(-1.0);
  EXPECT_NEAR(rilco_loss(ge, ga, gp, 0.25, "ap").item<double>(), ap(2.0) + 0.75 * agent + 0.25 * pseudo, 1e-12);
  EXPECT_NEAR(rilco_loss(ge, ga, gp, 0.5, "ap").item<double>(), ap(2.0) + 0.5 * agent + 0.5 * pseudo, 1e-12);
  // no pseudo-negatives: the plain risk, whatever the mix
  EXPECT_NEAR(rilco_loss(ge, ga, at::Tensor(), 0.25, "ap").item<double>(), ap(2.0) + agent, 1e-12);
  EXPECT_NEAR(rilco_loss(ge, ga, at::empty({0}, at::kDouble), 0.25, "ap").item<double>(), ap(2.0) + agent, 1e-12);
  // the reward l(-g): in (0, 1), increasing in g; l(-0) = 1/2
  const at::Tensor r = rilco_reward(at::tensor({-2.0, 0.0, 2.0}, at::kDouble), "ap");
  EXPECT_NEAR(r[1].item<double>(), 0.5, 1e-12);
  EXPECT_NEAR(r[2].item<double>(), ap(-2.0), 1e-12);
  EXPECT_GT(r[2].item<double>(), r[0].item<double>());
  EXPECT_TRUE(((r > 0) & (r < 1)).all().item<bool>());
}

TEST_F(RilcoUidTest, UidPuRiskAndNonNegativeCorrection) {
  const double a = 0.7;
  {
    // not corrected: R_expert > 0
    const at::Tensor fr = at::tensor({1.0, -0.5}, at::kDouble), ff = at::tensor({0.5, -1.0, 2.0}, at::kDouble);
    const double r_agent = a * (sp(0.5) + sp(-1.0) + sp(2.0)) / 3;
    const double r_expert = (sp(-1.0) + sp(0.5)) / 2 - a * (sp(-0.5) + sp(1.0) + sp(-2.0)) / 3;
    ASSERT_GT(r_expert, 0);
    const UidLoss l = uid_loss(fr, ff, a, true, false);
    EXPECT_FALSE(l.corrected);
    EXPECT_NEAR(l.risk_agent.item<double>(), r_agent, 1e-12);
    EXPECT_NEAR(l.risk_expert.item<double>(), r_expert, 1e-12);
    EXPECT_NEAR(l.loss.item<double>(), r_agent + r_expert, 1e-12);
    EXPECT_NEAR(l.loss.item<double>(), 0.993669, 1e-5);  // worked by hand
    // = -E_demo log D - a E_pi log(1 - D) + a E_pi log D (the form)
    const double direct = -(logsig(1.0) + logsig(-0.5)) / 2 - a * (logsig(-0.5) + logsig(1.0) + logsig(-2.0)) / 3 +
                          a * (logsig(0.5) + logsig(-1.0) + logsig(2.0)) / 3;
    EXPECT_NEAR(l.loss.item<double>(), direct, 1e-12);
  }
  {
    // corrected: demonstrations scored "real", agent scored "fake": R_expert < 0
    const at::Tensor fr = at::tensor({3.0, 3.0}, at::kDouble), ff = at::tensor({-3.0, -3.0}, at::kDouble);
    const double r_expert = sp(-3.0) - a * sp(3.0);
    ASSERT_LT(r_expert, 0);
    const UidLoss l = uid_loss(fr, ff, a, true, false);
    EXPECT_TRUE(l.corrected);
    EXPECT_NEAR(l.loss.item<double>(), -r_expert, 1e-12);
    EXPECT_NEAR(l.loss.item<double>(), 2.085424, 1e-5);  // worked by hand
    const UidLoss raw = uid_loss(fr, ff, a, false, false);  // without the correction
    EXPECT_FALSE(raw.corrected);
    EXPECT_NEAR(raw.loss.item<double>(), a * sp(-3.0) + r_expert, 1e-12);
    EXPECT_LT(raw.loss.item<double>(), 0);
  }
  // bce_negative: the labels swap, i.e. the same risk of -f
  const at::Tensor fr = at::tensor({0.3, -1.2}, at::kDouble), ff = at::tensor({0.8, 0.1}, at::kDouble);
  EXPECT_NEAR(uid_loss(fr, ff, a, true, true).loss.item<double>(),
              uid_loss(-fr, -ff, a, true, false).loss.item<double>(), 1e-12);
  EXPECT_NE(uid_loss(fr, ff, a, true, true).loss.item<double>(),
            uid_loss(fr, ff, a, true, false).loss.item<double>());
}

// ---- learners on synthetic data ----

// demonstrators with action +0.8; states ~ N(0, 1)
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

TransitionBatch agent_batch(int64_t n, int64_t ds, int64_t da) {
  TransitionBatch b;
  b.obs = at::randn({n, ds});
  b.act = at::full({n, da}, -0.8f);
  b.next_obs = b.obs;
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

double metric(const Metrics& m, const std::string& k) {
  for (const auto& kv : m)
    if (kv.first == k) return kv.second;
  return std::nan("");
}

TEST_F(RilcoUidTest, RilcoSplitsTheDataAndRewardsFromTheFirstNet) {
  auto trainer = trpo(3, 2);
  Rilco l(synthetic_demos(), {}, small_common(), "trpo", "Pendulum-v0");
  // two disjoint halves covering every row
  const at::Tensor all = std::get<0>(at::cat({l.half(0), l.half(1)}).sort());
  EXPECT_TRUE(all.equal(at::arange(400, at::kLong)));
  EXPECT_EQ(l.half(0).size(0), 200);
  const TransitionBatch fake = agent_batch(128, 3, 2);
  Metrics m;
  double pseudo = 0;
  for (int i = 0; i < 150; ++i) {
    m = l.update(fake, *trainer, i);
    pseudo += metric(m, "rilco/pseudo1") + metric(m, "rilco/pseudo2");
  }
  for (const auto& kv : m) EXPECT_TRUE(std::isfinite(kv.second)) << kv.first;
  TransitionBatch real = fake;
  real.act = at::full({128, 2}, 0.8f);
  const at::Tensor r_real = l.reward(real), r_fake = l.reward(fake);
  EXPECT_GT(r_real.mean().item<double>(), r_fake.mean().item<double>() + 0.3);
  EXPECT_TRUE(((r_fake > 0) & (r_fake < 1)).all().item<bool>());
  // the reward is l(-g1), net 1's, not net 2's
  const at::Tensor g1 = l.net(0)->forward(fake.obs, fake.act).detach();
  const at::Tensor g2 = l.net(1)->forward(fake.obs, fake.act).detach();
  EXPECT_TRUE(r_fake.allclose(rilco_reward(g1, "ap")));
  EXPECT_FALSE(r_fake.allclose(rilco_reward(g2, "ap"), 1e-4, 1e-4));
  // the demonstrations are all "expert" here: once both nets separate them from the agent, few
  // rows score negative, but early on pseudo-negatives are used
  EXPECT_GT(pseudo, 0);
}

// sets a reward net's output to `value` on every input (output layer: weights 0, bias value)
void constant_output(nets::RewardNet& net, float value) {
  c10::NoGradGuard no_grad;
  auto params = net->parameters();
  ASSERT_GE(params.size(), 2u);
  params[params.size() - 2].zero_();  // the output layer's weight, then its bias
  params.back().fill_(value);
}

TEST_F(RilcoUidTest, RilcoPseudoNegativesComeFromTheOtherNet) {
  // net 1 scores every row negative, net 2 every row positive: net 1's pseudo-negatives are
  // picked by net 2's scores (none qualify), net 2's by net 1's (every candidate, at most B)
  auto trainer = trpo(3, 2);
  Rilco l(synthetic_demos(), {}, small_common(), "trpo", "Pendulum-v0");
  constant_output(l.net(0), -10.0f);
  constant_output(l.net(1), 10.0f);
  const Metrics m = l.update(agent_batch(64, 3, 2), *trainer, 0);
  EXPECT_EQ(metric(m, "rilco/pseudo1"), 0.0);
  EXPECT_EQ(metric(m, "rilco/pseudo2"), static_cast<double>(small_common().batch_size));
}

TEST_F(RilcoUidTest, UidRanksTheExpertPartAboveTheAgentLikePart) {
  // PU data as UID models it: 70% of the demonstrations act like the agent (-0.8), 30% are the
  // expert (+0.8); with alpha = 0.7 the expert rows must score above the agent-like ones although
  // both are demonstrations
  auto trainer = trpo(3, 2);
  DemoTensors d = synthetic_demos();
  d.actions.narrow(0, 0, 280).fill_(-0.8f);
  Uid l(d, {}, small_common(), "trpo", "Pendulum-v0");
  const TransitionBatch fake = agent_batch(128, 3, 2);
  Metrics m;
  for (int i = 0; i < 200; ++i) m = l.update(fake, *trainer, i);
  for (const auto& kv : m) EXPECT_TRUE(std::isfinite(kv.second)) << kv.first;
  TransitionBatch expert = fake;
  expert.act = at::full({128, 2}, 0.8f);
  EXPECT_GT(l.reward(expert).mean().item<double>(), l.reward(fake).mean().item<double>() + 0.5);
  // at the PU optimum the expert-part estimate is 0.3 E_E[-log D] >= 0: no lasting correction
  EXPECT_GT(metric(m, "uid/risk_expert"), -0.2);
}

TEST_F(RilcoUidTest, SaveLoadRestoresRewardsAndTheNextUpdate) {
  auto trainer = trpo(3, 2);
  const TransitionBatch fake = agent_batch(64, 3, 2);
  auto roundtrip = [&](DiscriminatorLearner& a, DiscriminatorLearner& b) {
    for (int i = 0; i < 5; ++i) a.update(fake, *trainer, i);
    torch::serialize::OutputArchive out;
    a.save(out);
    std::stringstream ss;
    out.save_to(ss);
    torch::serialize::InputArchive in;
    in.load_from(ss);
    b.load(in);
    EXPECT_TRUE(a.reward(fake).equal(b.reward(fake))) << a.name();
    const Metrics ma = a.update(fake, *trainer, 5), mb = b.update(fake, *trainer, 5);
    ASSERT_EQ(ma.size(), mb.size());
    for (size_t i = 0; i < ma.size(); ++i) EXPECT_DOUBLE_EQ(ma[i].second, mb[i].second) << ma[i].first;
  };
  IlCommonConfig c2 = small_common();
  c2.seed = 99;  // a different split and stream until load
  const DemoTensors d = synthetic_demos();
  {
    Rilco a(d, {}, small_common(), "trpo", "x"), b(d, {}, c2, "trpo", "x");
    EXPECT_FALSE(a.half(0).equal(b.half(0)));
    roundtrip(a, b);
    EXPECT_TRUE(a.half(0).equal(b.half(0)));
  }
  {
    Uid a(d, {}, small_common(), "trpo", "x"), b(d, {}, c2, "trpo", "x");
    roundtrip(a, b);
  }
}

TEST_F(RilcoUidTest, BadConfigsAreRejected) {
  RilcoConfig rc;
  rc.mix = 1.5;
  EXPECT_THROW(Rilco(synthetic_demos(), rc, small_common(), "trpo", "x"), Error);
  rc = {};
  rc.loss = "hinge";
  EXPECT_THROW(Rilco(synthetic_demos(), rc, small_common(), "trpo", "x"), Error);
  UidConfig uc;
  uc.alpha = 1.0;
  EXPECT_THROW(Uid(synthetic_demos(), uc, small_common(), "trpo", "x"), Error);
  auto trainer = trpo(3, 2);
  Rilco l(synthetic_demos(), {}, small_common(), "trpo", "x");
  EXPECT_THROW(l.update(agent_batch(8, 4, 2), *trainer, 0), Error);  // wrong obs dim
}

}  // namespace
}  // namespace vild::algo
