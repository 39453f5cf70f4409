// nets/linear.h: the autograd graph's matrix products on nets::gemm_out. Every Linear layer of an
// Mlp, the shared-first-layer pass and the posterior's heads go through these two nodes, so
// autograd's products (forward, backward, and the gradient penalty's double backward) run on
// the same Eigen kernels as the hand-written passes instead of torch's at::mm. Each node's
// backward is written with the nodes themselves, so they are differentiable any number of
// times. tests/nets/linear_test.cc checks them against torch's own at::mm / at::linear graph
// (values, gradients and second derivatives).
#pragma once

#include <ATen/core/Tensor.h>
#include <torch/nn/modules/linear.h>

namespace vild::nets {

/// a b ([m, k] x [k, n], float32 CPU) with an autograd node whose backward uses product() again
at::Tensor product(const at::Tensor& a, const at::Tensor& b);
/// x w^T + bias (at::linear) with one autograd node; bias may be undefined; x [B, in], or any
/// leading dimensions [..., in] as at::linear takes
at::Tensor linear(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias);
/// Row i through head ids[i] of `heads` Linear layers stacked in one: weight [heads * d, in],
/// bias [heads * d] (rows [k d, (k + 1) d) are head k); x [B, in], ids [B] int64 in [0, heads)
/// -> [B, d]. The values of linear(x, weight, bias) viewed [B, heads, d] and gathered at ids,
/// without computing the heads a row does not use: the rows are grouped by head and each group
/// multiplies its own head (forward and backward, one autograd node). Its backward is
/// differentiable again through the gathered form (nets::linear on the scattered gradient).
at::Tensor selected_linear(const at::Tensor& x, const at::Tensor& ids, const at::Tensor& weight,
                           const at::Tensor& bias, int64_t heads);
/// linear() on a torch::nn::Linear's parameters
at::Tensor linear(const at::Tensor& x, const torch::nn::Linear& layer);

}  // namespace vild::nets
