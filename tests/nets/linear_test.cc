// nets::linear / nets::product (the autograd nodes on nets::gemm_out) against torch's own
// at::linear / at::mm graph, the oracle: values, first derivatives and the second derivatives
// the gradient penalty takes, for every layout the MLPs pass and both activations of the specs.
#include "nets/linear.h"

#include <ATen/Functions.h>
#include <ATen/TensorOperators.h>
#include <gtest/gtest.h>
#include <torch/autograd.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>
#include <vector>

#include "nets/mlp.h"
#include "vild/error.h"

namespace vild::nets {
namespace {

using torch::autograd::grad;

void expect_close(const at::Tensor& got, const at::Tensor& want, const std::string& what,
                  double tol = 2e-5) {
  ASSERT_TRUE(got.defined()) << what;
  ASSERT_EQ(got.sizes(), want.sizes()) << what;
  const double scale = 1.0 + want.abs().max().item<double>();
  EXPECT_LE((got - want).abs().max().item<double>(), tol * scale) << what;
}

at::Tensor act(const at::Tensor& x, Activation a) { return apply_activation(x, a); }

// [r, c] leaves: row-major, a transposed view, or a column slice of a wider matrix
// scaled by 1 / sqrt(c), so that products stay O(1) and tanh is not saturated (where 1 - y^2
// cancels and any rounding difference is magnified)
at::Tensor leaf(int64_t r, int64_t c, int layout) {
  at::Tensor t = layout == 0   ? at::randn({r, c})
                 : layout == 1 ? at::randn({c, r}).t()
                               : at::randn({r, c + 3}).narrow(1, 1, c);
  t.detach().mul_(1.0 / std::sqrt(static_cast<double>(c)));
  return t.detach().requires_grad_(true);
}

// y = f(act(x W^T + b)) with f a fixed random projection; returns y, dy/dx (with its graph) and
// the penalty |dy/dx|^2's gradients into x, W and b
struct Derivs {
  at::Tensor y, gx, gw, gb, ggx, ggw, ggb;
};

template <class Lin>
Derivs derivs(Lin lin, const at::Tensor& x, const at::Tensor& w, const at::Tensor& b,
              const at::Tensor& proj, Activation a) {
  Derivs d;
  const at::Tensor out = act(lin(x, w, b), a);
  d.y = (out * proj).sum();
  const auto g = grad({d.y}, {x, w, b}, {}, /*retain_graph=*/true, /*create_graph=*/true);
  d.gx = g[0];
  d.gw = g[1];
  d.gb = g[2];
  const at::Tensor penalty = g[0].pow(2).sum();
  const auto gg = grad({penalty}, {x, w, b}, {}, /*retain_graph=*/false, /*create_graph=*/false,
                       /*allow_unused=*/true);
  d.ggx = gg[0];
  d.ggw = gg[1];
  d.ggb = gg[2].defined() ? gg[2] : at::zeros_like(b);
  return d;
}

void expect_derivs_close(const Derivs& got, const Derivs& want, const std::string& what) {
  expect_close(got.y, want.y, what + " value", 1e-4);
  expect_close(got.gx, want.gx, what + " d/dx");
  expect_close(got.gw, want.gw, what + " d/dW");
  expect_close(got.gb, want.gb, what + " d/db");
  expect_close(got.ggx, want.ggx, what + " penalty d/dx");
  expect_close(got.ggw, want.ggw, what + " penalty d/dW");
  expect_close(got.ggb, want.ggb, what + " penalty d/db");
}

TEST(Linear, MatchesTorchUpToSecondDerivativesForEveryLayoutAndActivation) {
  at::manual_seed(3);
  const std::vector<std::tuple<int64_t, int64_t, int64_t>> shapes = {
      {1, 1, 1}, {7, 23, 100}, {256, 100, 100}, {512, 100, 1}, {5, 393, 17}};
  for (Activation a : {Activation::kTanh, Activation::kRelu}) {
    for (auto [n, in, out] : shapes) {
      for (int xl = 0; xl < 3; ++xl) {
        for (int wl = 0; wl < 3; ++wl) {
          const std::string what = to_string(a) + " " + std::to_string(n) + "x" +
                                   std::to_string(in) + "->" + std::to_string(out) + " layouts " +
                                   std::to_string(xl) + "/" + std::to_string(wl);
          const at::Tensor x = leaf(n, in, xl), w = leaf(out, in, wl);
          const at::Tensor b = at::randn({out}).requires_grad_(true);
          const at::Tensor proj = at::randn({n, out});
          const Derivs got = derivs([](const at::Tensor& x_, const at::Tensor& w_,
                                       const at::Tensor& b_) { return linear(x_, w_, b_); },
                                    x, w, b, proj, a);
          const Derivs want = derivs([](const at::Tensor& x_, const at::Tensor& w_,
                                        const at::Tensor& b_) { return at::linear(x_, w_, b_); },
                                     x, w, b, proj, a);
          expect_derivs_close(got, want, what);
        }
      }
    }
  }
}

TEST(Linear, ProductMatchesAtMmUpToSecondDerivatives) {
  at::manual_seed(4);
  for (auto [m, k, n] : std::vector<std::tuple<int64_t, int64_t, int64_t>>{
           {1, 1, 1}, {512, 6, 100}, {100, 256, 17}, {3, 100, 60}}) {
    for (int al = 0; al < 3; ++al) {
      const std::string what = std::to_string(m) + "x" + std::to_string(k) + "x" +
                               std::to_string(n) + " layout " + std::to_string(al);
      const at::Tensor a = leaf(m, k, al), b = leaf(k, n, 1 - al % 2);
      const at::Tensor proj = at::randn({m, n});
      auto run = [&](bool ours) {
        const at::Tensor y = ((ours ? product(a, b) : at::mm(a, b)).tanh() * proj).sum();
        const auto g = grad({y}, {a, b}, {}, true, true);
        const auto gg = grad({g[0].pow(2).sum() + g[1].pow(3).sum()}, {a, b});
        return std::vector<at::Tensor>{y, g[0], g[1], gg[0], gg[1]};
      };
      const auto got = run(true), want = run(false);
      for (size_t i = 0; i < got.size(); ++i)
        expect_close(got[i], want[i], what + " #" + std::to_string(i));
    }
  }
}

TEST(Linear, OnlyTheGradientsAskedForAndNoGraphWithoutGrad) {
  at::manual_seed(5);
  const at::Tensor x = at::randn({8, 5}), w = at::randn({3, 5}).requires_grad_(true);
  const at::Tensor b = at::randn({3});
  at::Tensor y = linear(x, w, b);
  ASSERT_TRUE(y.requires_grad());
  y.sum().backward();
  ASSERT_TRUE(w.grad().defined());
  expect_close(w.grad(), at::ones({8, 3}).t().mm(x), "d/dW of the sum");
  {
    at::NoGradGuard no_grad;
    EXPECT_FALSE(linear(x, w, b).requires_grad());
    EXPECT_FALSE(product(x, w.t()).requires_grad());
  }
  // no bias: the product alone
  expect_close(linear(x, w, at::Tensor()), at::mm(x, w.t()), "no bias");
  EXPECT_THROW(linear(x, at::randn({3, 4}), b), Error);
  // one row as a vector and a batch of batches, as at::linear takes them
  expect_close(linear(x[0], w, b), at::linear(x[0], w, b), "a 1-D input");
  const at::Tensor x3 = at::randn({2, 4, 5});
  expect_close(linear(x3, w, b), at::linear(x3, w, b), "a 3-D input");
}

TEST(Linear, ExactTorchOpsGuardGivesTorchsBits) {
  at::manual_seed(6);
  const at::Tensor x = at::randn({33, 100}), w = at::randn({17, 100}), b = at::randn({17});
  ExactTorchOpsGuard exact;
  EXPECT_TRUE(exact_torch_ops());
  EXPECT_TRUE(at::equal(linear(x, w, b), at::linear(x, w, b)));
  EXPECT_TRUE(at::equal(product(x, w.t()), at::mm(x, w.t())));
}

TEST(Linear, MlpGraphMatchesTorchsForwardGradientAndPenalty) {
  // an Mlp on the nodes (the production graph) against the same Mlp under ExactTorchOpsGuard,
  // which is torch's own Linear/tanh graph: the reward step's gradient penalty both ways
  at::manual_seed(7);
  for (Activation a : {Activation::kTanh, Activation::kRelu}) {
    Mlp mlp(23, std::vector<int64_t>{100, 100}, a, 1);
    const at::Tensor x = at::randn({64, 23}).requires_grad_(true);
    auto run = [&](bool exact) {
      std::unique_ptr<ExactTorchOpsGuard> guard;
      if (exact) guard = std::make_unique<ExactTorchOpsGuard>();
      mlp->zero_grad();
      const at::Tensor y = mlp->forward(x).sum();
      const at::Tensor gx = grad({y}, {x}, {}, true, true)[0];
      const at::Tensor gp = (gx.norm(2, 1) - 1).pow(2).mean();
      (y + 10 * gp).backward();
      std::vector<at::Tensor> out{y.detach(), gx.detach()};
      for (const auto& p : mlp->parameters()) out.push_back(p.grad().clone());
      return out;
    };
    const auto got = run(false), want = run(true);
    for (size_t i = 0; i < got.size(); ++i)
      expect_close(got[i], want[i], to_string(a) + " #" + std::to_string(i), 1e-4);
  }
}

// the reference's form of the posterior's heads: every head on every row, then row i's gathered
at::Tensor all_heads_gathered(const at::Tensor& x, const at::Tensor& ids, const at::Tensor& w,
                              const at::Tensor& b, int64_t heads) {
  const int64_t d = w.size(0) / heads;
  const at::Tensor all = at::linear(x, w, b).view({-1, heads, d});
  return all.gather(1, ids.view({-1, 1, 1}).expand({ids.size(0), 1, d})).squeeze(1);
}

TEST(SelectedLinear, MatchesEveryHeadGatheredUpToSecondDerivatives) {
  at::manual_seed(8);
  struct Shape {
    int64_t rows, in, heads, d;
  };
  // one row; heads left without rows (ids drawn from the first two of five); every head; one
  // head only; the Humanoid posterior's 376+17 -> 100 trunk's heads
  for (const Shape& sh : std::vector<Shape>{
           {1, 1, 1, 1}, {9, 23, 5, 2}, {256, 100, 10, 17}, {40, 100, 3, 6}, {64, 100, 7, 17}}) {
    for (int id_mode = 0; id_mode < 3; ++id_mode) {
      const int64_t hi = id_mode == 0   ? sh.heads
                         : id_mode == 1 ? std::min<int64_t>(2, sh.heads)
                                        : 1;
      const at::Tensor ids =
          at::randint(0, hi, {sh.rows}, at::kLong) + (id_mode == 2 ? sh.heads - 1 : 0);
      for (int xl = 0; xl < 3; ++xl) {
        const std::string what = std::to_string(sh.rows) + "x" + std::to_string(sh.in) + " -> " +
                                 std::to_string(sh.heads) + " heads of " + std::to_string(sh.d) +
                                 ", ids " + std::to_string(id_mode) + ", layout " +
                                 std::to_string(xl);
        const at::Tensor x = leaf(sh.rows, sh.in, xl), w = leaf(sh.heads * sh.d, sh.in, 0);
        const at::Tensor b = at::randn({sh.heads * sh.d}).requires_grad_(true);
        const at::Tensor proj = at::randn({sh.rows, sh.d});
        const int64_t k = sh.heads;
        const Derivs got =
            derivs([&](const at::Tensor& x_, const at::Tensor& w_,
                       const at::Tensor& b_) { return selected_linear(x_, ids, w_, b_, k); },
                   x, w, b, proj, Activation::kTanh);
        const Derivs want =
            derivs([&](const at::Tensor& x_, const at::Tensor& w_,
                       const at::Tensor& b_) { return all_heads_gathered(x_, ids, w_, b_, k); },
                   x, w, b, proj, Activation::kTanh);
        expect_derivs_close(got, want, what);
        // a plain backward (no create_graph) takes the grouped products
        const auto plain = grad({(tanh(selected_linear(x, ids, w, b, k)) * proj).sum()}, {x, w, b});
        expect_close(plain[0], want.gx, what + " plain d/dx");
        expect_close(plain[1], want.gw, what + " plain d/dW");
        expect_close(plain[2], want.gb, what + " plain d/db");
      }
    }
  }
}

TEST(SelectedLinear, WithoutGradItIsTheSameValuesAndBadIdsAreRefused) {
  at::manual_seed(9);
  const at::Tensor x = at::randn({30, 12}), w = at::randn({4 * 3, 12}), b = at::randn({4 * 3});
  const at::Tensor ids = at::randint(0, 4, {30}, at::kLong);
  {
    at::NoGradGuard no_grad;
    const at::Tensor y = selected_linear(x, ids, w.requires_grad_(true), b, 4);
    EXPECT_FALSE(y.requires_grad());
    expect_close(y, all_heads_gathered(x, ids, w, b, 4), "no grad");
  }
  {
    ExactTorchOpsGuard exact;
    EXPECT_TRUE(at::equal(selected_linear(x, ids, w, b, 4), all_heads_gathered(x, ids, w, b, 4)));
  }
  at::Tensor bad = ids.clone();
  bad[7] = 4;
  EXPECT_THROW(selected_linear(x, bad, w, b, 4), Error);
  bad[7] = -1;
  EXPECT_THROW(selected_linear(x, bad, w, b, 4), Error);
  EXPECT_THROW(selected_linear(x, ids, w, b, 5), Error);               // 12 rows are not 5 heads
  EXPECT_THROW(selected_linear(x, ids.to(at::kInt), w, b, 4), Error);  // ids must be int64
}

}  // namespace
}  // namespace vild::nets
