// nets/mlp_pass.h against autograd: outputs, parameter and input gradients, row ranges, the
// shared-first-layer pass, tanh and relu, with and without a head.
#include "nets/mlp_pass.h"

#include <ATen/Functions.h>
#include <ATen/TensorOperators.h>
#include <gtest/gtest.h>
#include <torch/csrc/autograd/autograd.h>

#include <vector>

#include "vild/error.h"

namespace vild::nets {
namespace {

TEST(MlpPass, MatchesAutogradForPlainPassesAndRowRanges) {
  at::manual_seed(3);
  for (auto act : {Activation::kTanh, Activation::kRelu}) {
    for (int64_t out_dim : {0, 2}) {
      Mlp mlp(5, std::vector<int64_t>{7, 6}, act, out_dim);
      const at::Tensor x = at::randn({9, 5}).requires_grad_(true);
      const at::Tensor y = mlp->forward(x);
      const at::Tensor g = at::randn(y.sizes());
      auto params = mlp->parameters();
      std::vector<at::Tensor> inputs = params;
      inputs.push_back(x);
      // autograd on rows 2..6 only: weight g's rows outside by 0
      at::Tensor mask = at::zeros({9, 1});
      mask.narrow(0, 2, 5).fill_(1);
      auto ref = torch::autograd::grad({(y * g * mask).sum()}, inputs);

      MlpPass pass = mlp_forward_cached(*mlp, x.detach());
      EXPECT_TRUE(at::allclose(pass.out, y.detach(), 1e-5, 1e-6));
      std::vector<at::Tensor> grads;
      at::Tensor gx = mlp_backward(*mlp, pass, g.narrow(0, 2, 5), &grads, true, 2, 5);
      ASSERT_EQ(grads.size(), params.size());
      for (size_t i = 0; i < params.size(); ++i) {
        EXPECT_TRUE(at::allclose(grads[i], ref[i], 1e-4, 1e-6)) << "parameter " << i;
      }
      EXPECT_TRUE(at::allclose(gx, ref.back().narrow(0, 2, 5), 1e-4, 1e-6));
      EXPECT_THROW(mlp_backward(*mlp, pass, g, &grads, false, 3, 9), vild::Error);
    }
  }
}

TEST(MlpPass, SharedPassGivesForwardSharedAndTheRowsGradient) {
  at::manual_seed(4);
  Mlp mlp(6, std::vector<int64_t>{8, 5}, Activation::kRelu, 1);
  const at::Tensor shared = at::randn({3, 4});
  const at::Tensor rows = at::randn({6, 2}).requires_grad_(true);  // k = 2
  const at::Tensor y = mlp->forward_shared(shared, rows);
  const at::Tensor g = at::randn(y.sizes());
  const at::Tensor ref = torch::autograd::grad({(y * g).sum()}, {rows})[0];
  MlpPass pass = mlp_forward_shared_cached(*mlp, shared, rows.detach());
  EXPECT_EQ(pass.k, 2);
  EXPECT_TRUE(at::allclose(pass.out, y.detach(), 1e-5, 1e-6));
  EXPECT_TRUE(at::allclose(mlp_backward(*mlp, pass, g, nullptr, true), ref, 1e-4, 1e-6));
  std::vector<at::Tensor> grads;
  EXPECT_THROW(mlp_backward(*mlp, pass, g, &grads, false), vild::Error);
  EXPECT_THROW(mlp_forward_shared_cached(*mlp, shared, at::randn({5, 2})), vild::Error);
}

}  // namespace
}  // namespace vild::nets
