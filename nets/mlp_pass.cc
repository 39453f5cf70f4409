#include "nets/mlp_pass.h"

#include <ATen/Functions.h>
#include <c10/core/GradMode.h>

#include "nets/gemm.h"
#include "vild/error.h"

namespace vild::nets {

namespace {

at::Tensor activate(const at::Tensor& z, Activation act) {
  return act == Activation::kTanh ? fast_tanh(z) : z.clamp_min_(0);
}

// g * act'(z) from the activation's output h (relu: h > 0; tanh: 1 - h^2, rounded as TRPO's
// value regression always did)
at::Tensor activation_backward(const at::Tensor& g, const at::Tensor& h, Activation act) {
  return act == Activation::kTanh ? g * (1.0 - h.square()) : at::threshold_backward(g, h, 0);
}

void ensure(std::vector<at::Tensor>& grads, size_t i, const at::Tensor& like) {
  if (grads.size() <= i) grads.resize(i + 1);
  if (!grads[i].defined() || !grads[i].sizes().equals(like.sizes()))
    grads[i] = at::empty_like(like);
}

// the remaining layers (after the first pre-activation z0) of a forward pass
void forward_rest(const MlpImpl& mlp, at::Tensor z, MlpPass& pass) {
  const auto& layers = mlp.hidden_layers();
  if (layers.empty()) {  // z is already the head's output
    pass.out = z;
    return;
  }
  at::Tensor h = activate(z, mlp.activation());
  for (size_t i = 1; i < layers.size(); ++i) {
    pass.inputs.push_back(h);
    h = activate(nets::addmm(layers[i]->bias, h, layers[i]->weight.t()), mlp.activation());
  }
  if (mlp.head()) {
    pass.inputs.push_back(h);
    pass.out = nets::addmm(mlp.head()->bias, h, mlp.head()->weight.t());
  } else {
    pass.out = h;
  }
}

// the layers in order, the head last
std::vector<const torch::nn::Linear*> linears(const MlpImpl& mlp) {
  std::vector<const torch::nn::Linear*> all;
  for (const auto& l : mlp.hidden_layers()) all.push_back(&l);
  if (mlp.head()) all.push_back(&mlp.head());
  return all;
}

}  // namespace

MlpPass mlp_forward_cached(const MlpImpl& mlp, const at::Tensor& x) {
  c10::NoGradGuard no_grad;
  const auto all = linears(mlp);
  VILD_CHECK(!all.empty(), "mlp_forward_cached: the Mlp has no layers");
  MlpPass pass;
  pass.x = x;
  const torch::nn::Linear& first = *all.front();
  forward_rest(mlp, nets::addmm(first->bias, x, first->weight.t()), pass);
  return pass;
}

MlpPass mlp_forward_shared_cached(const MlpImpl& mlp, const at::Tensor& shared,
                                  const at::Tensor& rows) {
  c10::NoGradGuard no_grad;
  const auto all = linears(mlp);
  const int64_t b = shared.size(0), s = shared.size(1), r = rows.size(1);
  VILD_CHECK(!all.empty() && b > 0 && rows.size(0) % b == 0 && s + r == mlp.in_dim(),
             "mlp_forward_shared_cached: shared ", shared.sizes(), " and rows ", rows.sizes(),
             " do not split an input of width ", mlp.in_dim(), " into k repeats");
  MlpPass pass;
  pass.shared = shared;
  pass.rows = rows;
  pass.k = rows.size(0) / b;
  const at::Tensor& w = (*all.front())->weight;
  at::Tensor zs = nets::addmm((*all.front())->bias, shared, w.narrow(1, 0, s).t());  // [B, H]
  at::Tensor z = nets::mm(rows, w.narrow(1, s, r).t());                              // [k B, H]
  z.view({pass.k, b, -1}).add_(zs);
  forward_rest(mlp, z, pass);
  return pass;
}

at::Tensor mlp_backward(const MlpImpl& mlp, const MlpPass& pass, const at::Tensor& g_out,
                        std::vector<at::Tensor>* grads, bool want_input_grad, int64_t begin,
                        int64_t len) {
  c10::NoGradGuard no_grad;
  const auto all = linears(mlp);
  const int64_t n = pass.out.size(0);
  if (len < 0) len = n - begin;
  VILD_CHECK(begin >= 0 && begin + len <= n && g_out.size(0) == len, "mlp_backward: rows [", begin,
             ", ", begin + len, ") and g_out ", g_out.sizes(), " do not fit a pass of ", n,
             " rows");
  VILD_CHECK(!pass.is_shared() || (grads == nullptr && begin == 0 && len == n),
             "mlp_backward: a shared pass gives the input gradient of all rows only");
  const bool has_head = static_cast<bool>(mlp.head());
  at::Tensor g = g_out;
  at::Tensor input_grad;
  for (size_t i = all.size(); i-- > 0;) {
    const at::Tensor& w = (*all[i])->weight;
    // the activation after hidden layer i (the head has none)
    const bool activated = !(has_head && i + 1 == all.size());
    if (activated) {
      // layer i's output h is the next layer's input, or the pass output for a trunk
      const at::Tensor& h = i + 1 < all.size() ? pass.inputs[i] : pass.out;
      g = activation_backward(g, h.narrow(0, begin, len), mlp.activation());
    }
    if (grads != nullptr) {
      const at::Tensor in =
          i == 0 ? pass.x.narrow(0, begin, len) : pass.inputs[i - 1].narrow(0, begin, len);
      ensure(*grads, 2 * i, w);
      ensure(*grads, 2 * i + 1, (*all[i])->bias);
      gemm_out((*grads)[2 * i], g.t(), in);
      at::sum_out((*grads)[2 * i + 1], g, {0});
    }
    if (i > 0) {
      g = nets::mm(g, w);
    } else if (want_input_grad) {
      input_grad = pass.is_shared()
                       ? nets::mm(g, w.narrow(1, pass.shared.size(1), pass.rows.size(1)))
                       : nets::mm(g, w);
    }
  }
  return input_grad;
}

void mlp_backward_to_grads(const MlpImpl& mlp, const MlpPass& pass, const at::Tensor& g_out) {
  auto params = mlp.parameters();
  std::vector<at::Tensor> grads;
  grads.reserve(params.size());
  for (const auto& p : params) grads.push_back(p.grad());
  mlp_backward(mlp, pass, g_out, &grads, false);
  for (size_t i = 0; i < params.size(); ++i) params[i].mutable_grad() = grads[i];
}

}  // namespace vild::nets
