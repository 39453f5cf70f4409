// ValueNet, TwinQ and the flat-parameter / target-update helpers
#include <ATen/Context.h>
#include <ATen/Functions.h>
#include <ATen/Parallel.h>
#include <ATen/TensorOperators.h>
#include <c10/core/GradMode.h>
#include <gtest/gtest.h>

#include <vector>

#include "nets/module_utils.h"
#include "nets/twin_q.h"
#include "nets/value_net.h"
#include "vild/error.h"

namespace vild::nets {
namespace {

class CriticsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    at::manual_seed(0);
    at::set_num_threads(1);
  }
};

TEST_F(CriticsTest, ValueNetShapeAndHeadInit) {
  ValueNet v(17);
  EXPECT_EQ(v->forward(at::randn({11, 17})).sizes(), (std::vector<int64_t>{11}));
  EXPECT_TRUE(at::equal(v->mlp()->head()->bias, at::zeros({1})));
  EXPECT_EQ(v->mlp()->hidden_layers().size(), 2u);
  EXPECT_EQ(v->mlp()->activation(), Activation::kTanh);
}

TEST_F(CriticsTest, TwinQIndependentHeads) {
  TwinQ q(5, 2, std::vector<int64_t>{16, 16});
  at::Tensor s = at::randn({8, 5}), a = at::randn({8, 2});
  auto out = q->forward(s, a);
  EXPECT_EQ(out.q1.sizes(), (std::vector<int64_t>{8}));
  EXPECT_EQ(out.q2.sizes(), (std::vector<int64_t>{8}));
  EXPECT_FALSE(at::allclose(out.q1, out.q2));
  EXPECT_TRUE(at::equal(q->q1(s, a), out.q1));
  EXPECT_EQ(q->q1_net()->in_dim(), 7);
  EXPECT_EQ(q->parameters().size(), 12u);
  at::Tensor a2 = at::randn({16, 2});
  auto shared = q->forward_shared_obs(s, a2);
  auto full = q->forward(at::cat({s, s}), a2);
  EXPECT_TRUE(at::allclose(shared.q1, full.q1, 1e-5, 1e-6));
  EXPECT_TRUE(at::allclose(shared.q2, full.q2, 1e-5, 1e-6));
  EXPECT_TRUE(at::allclose(q->q1_shared_obs(s, a2), full.q1, 1e-5, 1e-6));
}

TEST_F(CriticsTest, FlatParametersRoundTrip) {
  ValueNet v(3, std::vector<int64_t>{4});
  at::Tensor flat = flat_parameters(*v);
  EXPECT_EQ(flat.numel(), num_parameters(*v));
  EXPECT_EQ(flat.numel(), 3 * 4 + 4 + 4 + 1);
  set_flat_parameters(*v, flat + 1);
  EXPECT_TRUE(at::allclose(flat_parameters(*v), flat + 1));
  EXPECT_THROW(set_flat_parameters(*v, at::zeros({3})), vild::Error);
  v->forward(at::randn({2, 3})).sum().backward();
  EXPECT_EQ(flat_gradients(*v).numel(), flat.numel());
}

TEST_F(CriticsTest, HardAndSoftUpdates) {
  TwinQ a(3, 1, std::vector<int64_t>{8}), b(3, 1, std::vector<int64_t>{8});
  at::Tensor s = at::randn({4, 3}), act = at::randn({4, 1});
  at::Tensor ta = flat_parameters(*a), tb = flat_parameters(*b);
  soft_update(*a, *b, 0.25);
  EXPECT_TRUE(at::allclose(flat_parameters(*a), 0.75 * ta + 0.25 * tb, 1e-6, 1e-7));
  hard_update(*a, *b);
  EXPECT_TRUE(at::equal(a->forward(s, act).q1, b->forward(s, act).q1));
  TwinQ c(3, 1, std::vector<int64_t>{9});
  EXPECT_THROW(hard_update(*a, *c), vild::Error);
}

}  // namespace
}  // namespace vild::nets
