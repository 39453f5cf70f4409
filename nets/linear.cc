#include "nets/linear.h"

#include <ATen/Functions.h>
#include <c10/core/GradMode.h>
#include <torch/csrc/autograd/custom_function.h>

#include <vector>

#include "nets/gemm.h"
#include "nets/mlp.h"
#include "vild/error.h"

namespace vild::nets {

namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

bool recording(const at::Tensor& a, const at::Tensor& b, const at::Tensor& c = at::Tensor()) {
  return c10::GradMode::is_enabled() &&
         (a.requires_grad() || b.requires_grad() || (c.defined() && c.requires_grad()));
}

// a b; backward d a = g b^T, d b = a^T g, both through nets::product() (recorded when create_graph)
struct ProductNode : public torch::autograd::Function<ProductNode> {
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& a, const at::Tensor& b) {
    ctx->save_for_backward({a, b});
    return nets::mm(a, b);
  }
  static variable_list backward(AutogradContext* ctx, variable_list grad) {
    const variable_list s = ctx->get_saved_variables();
    at::Tensor ga, gb;
    if (ctx->needs_input_grad(0)) ga = nets::product(grad[0], s[1].t());
    if (ctx->needs_input_grad(1)) gb = nets::product(s[0].t(), grad[0]);
    return {ga, gb};
  }
};

// x w^T + b; backward d x = g w, d w = g^T x, d b = column sums of g
struct LinearNode : public torch::autograd::Function<LinearNode> {
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& x, const at::Tensor& w,
                            const at::Tensor& b) {
    ctx->save_for_backward({x, w});
    return nets::addmm(b, x, w.t());
  }
  static variable_list backward(AutogradContext* ctx, variable_list grad) {
    const variable_list s = ctx->get_saved_variables();
    const at::Tensor& g = grad[0];
    at::Tensor gx, gw, gb;
    if (ctx->needs_input_grad(0)) gx = nets::product(g, s[1]);
    if (ctx->needs_input_grad(1)) gw = nets::product(g.t(), s[0]);
    if (ctx->needs_input_grad(2)) gb = g.sum(0);
    return {gx, gw, gb};
  }
};

}  // namespace

at::Tensor product(const at::Tensor& a, const at::Tensor& b) {
  if (exact_torch_ops()) return at::mm(a, b);
  if (recording(a, b)) return ProductNode::apply(a, b);
  return nets::mm(a, b);
}

at::Tensor linear(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias) {
  if (x.dim() != 2 && x.dim() >= 1 && weight.dim() == 2) {
    // as at::linear: any leading dimensions, the rows flattened into one
    std::vector<int64_t> sizes = x.sizes().vec();
    sizes.back() = weight.size(0);
    return linear(x.reshape({-1, x.size(-1)}), weight, bias).view(sizes);
  }
  VILD_CHECK(x.dim() == 2 && weight.dim() == 2 && x.size(1) == weight.size(1) &&
                 (!bias.defined() || (bias.dim() == 1 && bias.size(0) == weight.size(0))),
             "nets::linear: input ", x.sizes(), ", weight ", weight.sizes(), ", bias ",
             bias.defined() ? bias.sizes() : at::IntArrayRef{},
             ": expected [B, in], [out, in] and [out]");
  if (exact_torch_ops()) return at::linear(x, weight, bias);
  if (!bias.defined()) return nets::product(x, weight.t());
  if (recording(x, weight, bias)) return LinearNode::apply(x, weight, bias);
  return nets::addmm(bias, x, weight.t());
}

at::Tensor linear(const at::Tensor& x, const torch::nn::Linear& layer) {
  return linear(x, layer->weight, layer->bias);
}

}  // namespace vild::nets
