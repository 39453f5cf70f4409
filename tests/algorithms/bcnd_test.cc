// BCND (algorithms/bc/bcnd.h): the old ensemble's weights, their normalisation and the weighted
// log-likelihood on tiny tensors against hand-computed values; on a two-mode data set the rounds
// move the ensemble from BC's average towards the majority mode; save/load resumes exactly.
#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "algorithms/bc/bc.h"
#include "algorithms/bc/bcnd.h"
#include "tests/test_fixture.h"
#include "vild/error.h"

namespace vild::algo {
namespace {

class BcndTest : public test::SeededTest {};

TEST_F(BcndTest, WeightsAreTheOldEnsemblesDensity) {
  // K = 2 old policies, B = 2 rows: densities [[0.2, 0.6], [0.4, 0.2]] -> R = [0.3, 0.4]
  const at::Tensor lp = at::log(at::tensor({0.2, 0.6, 0.4, 0.2}, at::kDouble).view({2, 2}));
  const at::Tensor log_r = bcnd_log_weights(lp);
  EXPECT_NEAR(log_r[0].item<double>(), std::log(0.3), 1e-12);
  EXPECT_NEAR(log_r[1].item<double>(), std::log(0.4), 1e-12);
  // normalised to mean 1, proportional to R: [0.3, 0.4] / 0.35
  const at::Tensor w = bcnd_weights(log_r, 2);
  EXPECT_NEAR(w[0].item<double>(), 0.3 / 0.35, 1e-12);
  EXPECT_NEAR(w[1].item<double>(), 0.4 / 0.35, 1e-12);
  // R = [1, 3] -> [0.5, 1.5]: the likelier row weighs more
  const at::Tensor w2 = bcnd_weights(at::log(at::tensor({1.0, 3.0}, at::kDouble)), 2);
  EXPECT_NEAR(w2[0].item<double>(), 0.5, 1e-12);
  EXPECT_NEAR(w2[1].item<double>(), 1.5, 1e-12);
  // the first round: ones
  EXPECT_TRUE(bcnd_weights(at::Tensor(), 3).equal(at::ones({3})));
  EXPECT_THROW(bcnd_log_weights(at::zeros({3})), Error);
}

TEST_F(BcndTest, LossIsTheWeightedNegativeLogLikelihood) {
  const at::Tensor lp = at::tensor({-1.0, -2.0}, at::kDouble).requires_grad_(true);
  const at::Tensor w = at::tensor({0.5, 1.5}, at::kDouble);
  const at::Tensor l = bcnd_loss(lp, w);
  EXPECT_NEAR(l.item<double>(), 1.75, 1e-12);  // -(0.5 (-1) + 1.5 (-2)) / 2
  l.backward();
  // d/d log pi_i = -w_i / B; the weights carry no gradient
  EXPECT_NEAR(lp.grad()[0].item<double>(), -0.25, 1e-12);
  EXPECT_NEAR(lp.grad()[1].item<double>(), -0.75, 1e-12);
}

// one state-free task: 70% of the rows act +0.6, 30% act -0.6 (states ~ N(0, 1), uninformative)
DemoTensors two_mode_demos(int64_t n = 600) {
  DemoTensors d;
  d.states = at::randn({n, 2});
  d.actions = at::full({n, 1}, 0.6f);
  const int64_t bad = n * 3 / 10;
  d.actions.narrow(0, n - bad, bad).fill_(-0.6f);
  d.ids = at::zeros({n}, at::kLong);
  d.ids.narrow(0, n - bad, bad).fill_(1);
  d.num_demonstrators = 2;
  std::vector<int64_t> a, b;
  for (int64_t i = 0; i < n; ++i) (i < n - bad ? a : b).push_back(i);
  d.demonstrator_rows = {a, b};
  d.true_cov = {NAN, NAN};
  d.noise_models = {"", ""};
  return d;
}

BcConfig small_config() {
  BcConfig c;
  c.hidden = {16};
  c.lr = 1e-2;
  c.batch_size = 128;
  c.seed = 3;
  c.bcnd.ensemble = 3;
  c.bcnd.round_steps = 300;
  return c;
}

double mean_action(SupervisedLearner& l) {
  return l.act(at::randn({256, 2})).mean().item<double>();
}

TEST_F(BcndTest, RoundsMoveTheEnsembleToTheMajorityMode) {
  const DemoTensors d = two_mode_demos();
  Bcnd l(d, small_config(), "Pendulum-v0");
  for (int64_t s = 0; s < 300; ++s) l.update(s);
  EXPECT_EQ(l.round(), 0);
  // round 0 is BC: the mean of the two modes, 0.7 (0.6) + 0.3 (-0.6) = 0.24
  const double bc_mean = mean_action(l);
  EXPECT_NEAR(bc_mean, 0.24, 0.1);
  // round 1's weights come from the ensemble as round 0 left it: R = 1/K sum_k pi_k(a | s)
  at::Tensor want;
  {
    c10::NoGradGuard no_grad;
    std::vector<at::Tensor> lp;
    for (auto& p : l.policies()) lp.push_back(p->log_prob(d.states, d.actions));
    want = bcnd_weights(bcnd_log_weights(at::stack(lp, 0)), d.rows());
  }
  l.update(300);
  EXPECT_EQ(l.round(), 1);
  const at::Tensor all = at::arange(d.rows(), at::kLong);
  const at::Tensor w = l.weights(all);
  EXPECT_TRUE(w.allclose(want, 1e-6, 1e-6));
  // a minibatch's weights are its rows' R normalised over the minibatch
  const at::Tensor some = at::tensor({3, 450, 7}, at::kLong);
  EXPECT_TRUE(l.weights(some).allclose(
      bcnd_weights(at::log(want.index_select(0, some)), 3), 1e-5, 1e-6));
  // round 1's weights: the old ensemble (BC, centred near 0.24) finds +0.6 likelier than -0.6
  const double w_good = w.narrow(0, 0, 420).mean().item<double>(), w_bad = w.narrow(0, 420, 180).mean().item<double>();
  EXPECT_GT(w_good, w_bad);
  EXPECT_NEAR(w.mean().item<double>(), 1.0, 1e-5);
  for (int64_t s = 301; s < 1500; ++s) l.update(s);
  EXPECT_EQ(l.round(), 4);
  const double final_mean = mean_action(l);
  EXPECT_GT(final_mean, bc_mean + 0.15) << "BC " << bc_mean << ", BCND " << final_mean;
  EXPECT_GT(final_mean, 0.45);
  EXPECT_EQ(l.progress_values()[0], 4.0);
}

TEST_F(BcndTest, SaveLoadResumesExactly) {
  const DemoTensors d = two_mode_demos();
  BcConfig c2 = small_config();
  c2.seed = 77;
  Bcnd a(d, small_config(), "x"), b(d, c2, "x");
  for (int64_t s = 0; s < 320; ++s) a.update(s);  // into round 1
  torch::serialize::OutputArchive out;
  a.save(out);
  std::stringstream ss;
  out.save_to(ss);
  torch::serialize::InputArchive in;
  in.load_from(ss);
  b.load(in);
  EXPECT_EQ(b.round(), 1);
  const at::Tensor obs = at::randn({8, 2});
  EXPECT_TRUE(a.act(obs).equal(b.act(obs)));
  const at::Tensor all = at::arange(d.rows(), at::kLong);
  EXPECT_TRUE(a.weights(all).equal(b.weights(all)));
  for (int64_t s = 320; s < 325; ++s) {
    const Metrics ma = a.update(s), mb = b.update(s);
    for (size_t i = 0; i < ma.size(); ++i) EXPECT_DOUBLE_EQ(ma[i].second, mb[i].second) << ma[i].first;
  }
  EXPECT_TRUE(a.act(obs).equal(b.act(obs)));
  // a different ensemble size is refused
  BcConfig c3 = small_config();
  c3.bcnd.ensemble = 2;
  Bcnd c(d, c3, "x");
  torch::serialize::InputArchive in2;
  std::stringstream ss2;
  out.save_to(ss2);
  in2.load_from(ss2);
  EXPECT_THROW(c.load(in2), Error);
}

TEST_F(BcndTest, FactoryAndBadConfigs) {
  const auto names = supervised_methods();
  EXPECT_NE(std::find(names.begin(), names.end(), "bcnd"), names.end());
  auto l = make_supervised_learner("bcnd", two_mode_demos(), small_config(), "x");
  EXPECT_EQ(l->name(), "bcnd");
  BcConfig c = small_config();
  c.bcnd.ensemble = 0;
  EXPECT_THROW(make_supervised_learner("bcnd", two_mode_demos(), c, "x"), Error);
  c = small_config();
  c.bcnd.round_steps = 0;
  EXPECT_THROW(make_supervised_learner("bcnd", two_mode_demos(), c, "x"), Error);
}

}  // namespace
}  // namespace vild::algo
