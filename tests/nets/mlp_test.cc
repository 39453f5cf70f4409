#include "tests/test_fixture.h"
#include "nets/mlp.h"

#include <ATen/Context.h>
#include <ATen/Functions.h>
#include <ATen/Parallel.h>
#include <ATen/TensorOperators.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "vild/error.h"

namespace vild::nets {
namespace {

class MlpTest : public test::SeededTest {};

// ---- shapes ----

TEST_F(MlpTest, OutputShapesOverAGrid) {
  for (int64_t in : {1, 3, 17}) {
    for (auto hidden :
         {std::vector<int64_t>{}, std::vector<int64_t>{5}, std::vector<int64_t>{4, 6}}) {
      for (int64_t out : {0, 1, 6}) {
        Mlp m(in, hidden, Activation::kTanh, out);
        const int64_t expect = out > 0 ? out : (hidden.empty() ? in : hidden.back());
        EXPECT_EQ(m->out_features(), expect);
        EXPECT_EQ(m->forward(at::randn({7, in})).sizes(), (std::vector<int64_t>{7, expect}));
      }
    }
  }
}

// ---- parameter order and init ----

TEST_F(MlpTest, ParameterOrderIsLayerOrder) {
  Mlp m(3, std::vector<int64_t>{4, 5}, Activation::kRelu, 2);
  std::vector<std::string> names;
  for (const auto& kv : m->named_parameters()) names.push_back(kv.key());
  EXPECT_EQ(names, (std::vector<std::string>{"l0.weight", "l0.bias", "l1.weight", "l1.bias",
                                             "head.weight", "head.bias"}));
}

TEST_F(MlpTest, HiddenLayersDefaultInitAndHeadScaledByTenth) {
  // same seed, same construction order: the hidden layers equal torch's default Linear init and
  // the head is default init * 0.1 with zero bias (spec §0.1)
  at::manual_seed(42);
  Mlp m(6, std::vector<int64_t>{8, 9}, Activation::kTanh, 3);
  at::manual_seed(42);
  torch::nn::Linear l0(6, 8), l1(8, 9), head(9, 3);
  EXPECT_TRUE(at::equal(m->hidden_layers()[0]->weight, l0->weight));
  EXPECT_TRUE(at::equal(m->hidden_layers()[1]->bias, l1->bias));
  EXPECT_TRUE(at::allclose(m->head()->weight, head->weight * 0.1));
  EXPECT_TRUE(at::equal(m->head()->bias, at::zeros({3})));
  EXPECT_LE(m->head()->weight.abs().max().item<double>(), 0.1 / 3.0 + 1e-7);  // 1/sqrt(9)
}

// ---- activations ----

TEST_F(MlpTest, ActivationsAndParsing) {
  Mlp relu(4, std::vector<int64_t>{16}, Activation::kRelu);
  EXPECT_GE(relu->forward(at::randn({32, 4})).min().item<float>(), 0.0f);
  Mlp tanh(4, std::vector<int64_t>{16}, Activation::kTanh);
  EXPECT_LE(tanh->forward(at::randn({32, 4}) * 100).abs().max().item<float>(), 1.0f);
  EXPECT_EQ(parse_activation("tanh"), Activation::kTanh);
  EXPECT_EQ(parse_activation("relu"), Activation::kRelu);
  EXPECT_EQ(to_string(Activation::kRelu), "relu");
  EXPECT_THROW(parse_activation("sigmoid"), vild::Error);
  EXPECT_THROW(Mlp(0, std::vector<int64_t>{4}, Activation::kTanh), vild::Error);
}

// ---- fast paths ----

TEST_F(MlpTest, FastTanhMatchesTanhAndItsGradient) {
  at::Tensor x = at::linspace(-12, 12, 100001);
  EXPECT_LT((fast_tanh(x) - at::tanh(x)).abs().max().item<float>(), 1e-6f);
  at::Tensor a = at::randn({7, 5}).requires_grad_(true);
  at::Tensor b = a.detach().clone().requires_grad_(true);
  (fast_tanh(a) * at::arange(35).view({7, 5})).sum().backward();
  (at::tanh(b) * at::arange(35).view({7, 5})).sum().backward();
  EXPECT_TRUE(at::allclose(a.grad(), b.grad(), 1e-5, 1e-6));
  // a float gives the same bits wherever it sits: in a block of 8 lanes or in the padded tail
  at::Tensor row = at::randn({37}) * 3;
  row[5] = 0.0003f;  // the small-|x| branch, in a full block
  const at::Tensor whole = fast_tanh(row);
  for (int64_t i = 0; i < row.numel(); ++i) {
    EXPECT_EQ(whole[i].item<float>(), fast_tanh(row.narrow(0, i, 1)).item<float>()) << i;
  }
  // other dtypes fall back to at::tanh
  at::Tensor d = at::randn({4}, at::kDouble);
  EXPECT_TRUE(at::equal(fast_tanh(d), at::tanh(d)));
}

TEST_F(MlpTest, ForwardSharedEqualsForwardOnRepeatedRows) {
  for (auto hidden : {std::vector<int64_t>{8, 6}, std::vector<int64_t>{}}) {
    Mlp m(5, hidden, Activation::kRelu, 1);
    at::Tensor s = at::randn({4, 3}), r = at::randn({8, 2});
    at::Tensor full = m->forward(at::cat({at::cat({s, s}), r}, 1));
    EXPECT_TRUE(at::allclose(m->forward_shared(s, r), full, 1e-5, 1e-6));
  }
  Mlp m(5, std::vector<int64_t>{4}, Activation::kTanh, 1);
  EXPECT_THROW(m->forward_shared(at::randn({4, 3}), at::randn({6, 2})), vild::Error);
}

}  // namespace
}  // namespace vild::nets
