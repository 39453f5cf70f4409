// nets/mlp_pass.h: a hand-written forward pass over an Mlp that keeps its activations, and the
// matching backward pass (plain matmuls, no autograd graph). SAC's analytic update uses it; the
// tests compare it with autograd.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <vector>

#include "nets/mlp.h"

namespace vild::nets {

/// the activations of one forward pass (see mlp_forward_cached / mlp_forward_shared_cached)
struct MlpPass {
  std::vector<at::Tensor> inputs;  // the input of every layer after the first (post-activation)
  at::Tensor x;                    // the input of the first layer (plain pass)
  at::Tensor shared, rows;         // shared-first-layer pass: forward_shared(shared, rows)
  at::Tensor out;                  // the Mlp's output: the head's, or the last activation
  int64_t k = 1;                   // shared pass: rows.size(0) / shared.size(0)
  bool is_shared() const { return shared.defined(); }
};

/// mlp.forward(x), keeping the activations (no autograd graph is built)
MlpPass mlp_forward_cached(const MlpImpl& mlp, const at::Tensor& x);
/// mlp.forward_shared(shared, rows), keeping the activations
MlpPass mlp_forward_shared_cached(const MlpImpl& mlp, const at::Tensor& shared,
                                  const at::Tensor& rows);

/// backpropagates g_out (d loss / d out, [N, out]) through rows [begin, begin + len) of a plain
/// pass (len -1: all rows; g_out then has len rows). grads != nullptr: the parameter gradients in
/// the Mlp's parameter order (l0.weight, l0.bias, ..., head.weight, head.bias) are written into
/// it (allocated when undefined, overwritten otherwise). Returns d loss / d x for those rows when
/// want_input_grad, else an undefined tensor. A shared pass supports the input gradient w.r.t.
/// `rows` only (grads must be null, all rows).
at::Tensor mlp_backward(const MlpImpl& mlp, const MlpPass& pass, const at::Tensor& g_out,
                        std::vector<at::Tensor>* grads, bool want_input_grad, int64_t begin = 0,
                        int64_t len = -1);
/// mlp_backward of a plain pass over all rows with the parameter gradients written into each
/// parameter's .grad (allocated once, then overwritten in place), ready for an optimiser step
void mlp_backward_to_grads(const MlpImpl& mlp, const MlpPass& pass, const at::Tensor& g_out);

}  // namespace vild::nets
