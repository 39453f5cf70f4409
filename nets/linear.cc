#include "nets/linear.h"

#include <ATen/Functions.h>
#include <c10/core/GradMode.h>
#include <torch/csrc/autograd/custom_function.h>

#include <algorithm>
#include <cstdint>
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

// rows grouped by head: order[start[k] .. start[k + 1]) are the rows of head k, in row order
struct HeadGroups {
  std::vector<int64_t> order, start;
};

HeadGroups group_rows(const at::Tensor& ids, int64_t heads) {
  const int64_t n = ids.size(0);
  const int64_t* id = ids.data_ptr<int64_t>();
  HeadGroups g;
  g.start.assign(static_cast<size_t>(heads) + 1, 0);
  for (int64_t i = 0; i < n; ++i) {
    VILD_CHECK(id[i] >= 0 && id[i] < heads, "nets::selected_linear: row ", i, " has head id ",
               id[i], ", expected one in [0, ", heads, ")");
    ++g.start[static_cast<size_t>(id[i]) + 1];
  }
  for (int64_t k = 0; k < heads; ++k) g.start[k + 1] += g.start[k];
  std::vector<int64_t> next(g.start.begin(), g.start.end() - 1);
  g.order.resize(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) g.order[static_cast<size_t>(next[id[i]]++)] = i;
  return g;
}

// rows of src [n, w] (contiguous) in the order of `order`, into dst [n, w]
void gather_rows(const float* src, const std::vector<int64_t>& order, int64_t w, float* dst) {
  for (size_t j = 0; j < order.size(); ++j)
    std::copy_n(src + order[j] * w, w, dst + static_cast<int64_t>(j) * w);
}

// the inverse: row j of src goes to row order[j] of dst
void scatter_rows(const float* src, const std::vector<int64_t>& order, int64_t w, float* dst) {
  for (size_t j = 0; j < order.size(); ++j)
    std::copy_n(src + static_cast<int64_t>(j) * w, w, dst + order[j] * w);
}

// out[i] = x[i] W_{ids[i]}^T + b_{ids[i]}, each head's rows one product
at::Tensor selected_forward(const at::Tensor& x, const HeadGroups& g, const at::Tensor& w,
                            const at::Tensor& b, int64_t heads, at::Tensor* grouped_x) {
  const int64_t n = x.size(0), in = x.size(1), d = w.size(0) / heads;
  const at::Tensor xc = x.contiguous(), wc = w.contiguous(), bc = b.contiguous();
  at::Tensor xp = at::empty({n, in}, x.options());
  gather_rows(xc.data_ptr<float>(), g.order, in, xp.data_ptr<float>());
  at::Tensor outp = at::empty({n, d}, x.options());
  float* o = outp.data_ptr<float>();
  const float* bp = bc.data_ptr<float>();
  for (int64_t k = 0; k < heads; ++k) {
    const int64_t r0 = g.start[k], rows = g.start[k + 1] - r0;
    if (rows == 0) continue;
    for (int64_t r = r0; r < r0 + rows; ++r) std::copy_n(bp + k * d, d, o + r * d);
    // x_k [rows, in] times W_k^T: W_k [d, in] row-major is its transpose's storage
    gemm_raw(rows, d, in, xp.data_ptr<float>() + r0 * in, in, false,
             wc.data_ptr<float>() + k * d * in, in, true, o + r0 * d, d, /*accumulate=*/true);
  }
  at::Tensor out = at::empty({n, d}, x.options());
  scatter_rows(o, g.order, d, out.data_ptr<float>());
  if (grouped_x != nullptr) *grouped_x = xp;
  return out;
}

// the gathered form: [B, d] -> [B, heads * d] with row i's d values in its head's columns
at::Tensor scatter_to_heads(const at::Tensor& g, const at::Tensor& ids, int64_t heads) {
  const int64_t d = g.size(1);
  const at::Tensor cols = ids.view({-1, 1}) * d + at::arange(d, ids.options()).view({1, -1});
  return at::zeros({g.size(0), heads * d}, g.options()).scatter(1, cols, g);
}

struct SelectedLinearNode : public torch::autograd::Function<SelectedLinearNode> {
  static at::Tensor forward(AutogradContext* ctx, const at::Tensor& x, const at::Tensor& w,
                            const at::Tensor& b, const at::Tensor& ids, int64_t heads) {
    at::Tensor xp;
    const at::Tensor out = selected_forward(x, group_rows(ids, heads), w, b, heads, &xp);
    ctx->save_for_backward({x, w});
    ctx->saved_data["ids"] = ids;
    ctx->saved_data["grouped_x"] = xp;
    ctx->saved_data["heads"] = heads;
    return out;
  }
  static variable_list backward(AutogradContext* ctx, variable_list grad) {
    const variable_list s = ctx->get_saved_variables();
    const at::Tensor ids = ctx->saved_data["ids"].toTensor();
    const int64_t heads = ctx->saved_data["heads"].toInt();
    at::Tensor gx, gw, gb;
    if (c10::GradMode::is_enabled()) {
      // create_graph: the gathered form's backward, recorded (the first derivatives' graph)
      const at::Tensor full = scatter_to_heads(grad[0], ids, heads);
      if (ctx->needs_input_grad(0)) gx = nets::product(full, s[1]);
      if (ctx->needs_input_grad(1)) gw = nets::product(full.t(), s[0]);
      if (ctx->needs_input_grad(2)) gb = full.sum(0);
      return {gx, gw, gb, at::Tensor(), at::Tensor()};
    }
    const HeadGroups g = group_rows(ids, heads);
    const at::Tensor& w = s[1];
    const at::Tensor xp = ctx->saved_data["grouped_x"].toTensor(), wc = w.contiguous();
    const int64_t n = xp.size(0), in = xp.size(1), d = w.size(0) / heads;
    at::Tensor gp = at::empty({n, d}, xp.options());
    gather_rows(grad[0].contiguous().data_ptr<float>(), g.order, d, gp.data_ptr<float>());
    const float* gpp = gp.data_ptr<float>();
    at::Tensor gxp;
    if (ctx->needs_input_grad(0)) gxp = at::empty({n, in}, xp.options());
    if (ctx->needs_input_grad(1)) gw = at::zeros_like(w);
    if (ctx->needs_input_grad(2)) gb = at::zeros({w.size(0)}, xp.options());
    for (int64_t k = 0; k < heads; ++k) {
      const int64_t r0 = g.start[k], rows = g.start[k + 1] - r0;
      if (rows == 0) continue;
      const float* gk = gpp + r0 * d;
      // d x_k = g_k W_k, d W_k = g_k^T x_k, d b_k = column sums of g_k
      if (gxp.defined())
        gemm_raw(rows, in, d, gk, d, false, wc.data_ptr<float>() + k * d * in, in, false,
                 gxp.data_ptr<float>() + r0 * in, in, false);
      if (gw.defined())
        gemm_raw(d, in, rows, gk, d, true, xp.data_ptr<float>() + r0 * in, in, false,
                 gw.data_ptr<float>() + k * d * in, in, false);
      if (gb.defined()) {
        float* bk = gb.data_ptr<float>() + k * d;
        for (int64_t r = 0; r < rows; ++r)
          for (int64_t j = 0; j < d; ++j) bk[j] += gk[r * d + j];
      }
    }
    if (gxp.defined()) {
      gx = at::empty({n, in}, xp.options());
      scatter_rows(gxp.data_ptr<float>(), g.order, in, gx.data_ptr<float>());
    }
    return {gx, gw, gb, at::Tensor(), at::Tensor()};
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

at::Tensor selected_linear(const at::Tensor& x, const at::Tensor& ids, const at::Tensor& weight,
                           const at::Tensor& bias, int64_t heads) {
  VILD_CHECK(heads > 0 && x.dim() == 2 && weight.dim() == 2 && bias.defined() &&
                 x.size(1) == weight.size(1) && weight.size(0) % heads == 0 && bias.dim() == 1 &&
                 bias.size(0) == weight.size(0) && ids.dim() == 1 && ids.size(0) == x.size(0) &&
                 ids.scalar_type() == at::kLong,
             "nets::selected_linear: input ", x.sizes(), ", ids ", ids.sizes(), " ",
             ids.scalar_type(), ", weight ", weight.sizes(), ", bias ",
             bias.defined() ? bias.sizes() : at::IntArrayRef{}, ", ", heads,
             " heads: expected [B, in], [B] int64, [heads * d, in] and [heads * d]");
  const int64_t d = weight.size(0) / heads;
  if (exact_torch_ops() || x.scalar_type() != at::kFloat || !x.device().is_cpu()) {
    const at::Tensor all = at::linear(x, weight, bias).view({-1, heads, d});
    return all.gather(1, ids.view({-1, 1, 1}).expand({ids.size(0), 1, d})).squeeze(1);
  }
  const at::Tensor id = ids.contiguous();
  if (recording(x, weight, bias)) return SelectedLinearNode::apply(x, weight, bias, id, heads);
  return selected_forward(x, group_rows(id, heads), weight, bias, heads, nullptr);
}

at::Tensor linear(const at::Tensor& x, const torch::nn::Linear& layer) {
  return linear(x, layer->weight, layer->bias);
}

}  // namespace vild::nets
