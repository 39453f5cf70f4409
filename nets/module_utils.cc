#include "nets/module_utils.h"

#include <ATen/Functions.h>
#include <c10/core/GradMode.h>

#include <vector>

#include "vild/error.h"

namespace vild::nets {

int64_t num_parameters(const torch::nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

at::Tensor flat_parameters(const torch::nn::Module& m) {
  std::vector<at::Tensor> parts;
  for (const auto& p : m.parameters()) parts.push_back(p.detach().reshape({-1}));
  return at::cat(parts);
}

void set_flat_parameters(torch::nn::Module& m, const at::Tensor& flat) {
  const int64_t n = num_parameters(m);
  VILD_CHECK(flat.dim() == 1 && flat.numel() == n, "set_flat_parameters: vector has shape ",
             flat.sizes(), " but the module has ", n, " parameters");
  c10::NoGradGuard no_grad;
  int64_t offset = 0;
  for (auto& p : m.parameters()) {
    const int64_t k = p.numel();
    p.copy_(flat.narrow(0, offset, k).view_as(p));
    offset += k;
  }
}

at::Tensor flat_gradients(const torch::nn::Module& m) {
  std::vector<at::Tensor> parts;
  for (const auto& p : m.parameters()) {
    parts.push_back(p.grad().defined() ? p.grad().reshape({-1}) : at::zeros({p.numel()}));
  }
  return at::cat(parts);
}

namespace {
void check_same(const std::vector<at::Tensor>& a, const std::vector<at::Tensor>& b,
                const char* what) {
  VILD_CHECK(a.size() == b.size(), what, ": the modules have ", a.size(), " and ", b.size(),
             " parameter tensors (build the target with the same options)");
  for (size_t i = 0; i < a.size(); ++i) {
    VILD_CHECK(a[i].sizes() == b[i].sizes(), what, ": parameter ", i, " has shape ", a[i].sizes(),
               " in the target but ", b[i].sizes(), " in the source");
  }
}
}  // namespace

void hard_update(torch::nn::Module& target, const torch::nn::Module& source) {
  c10::NoGradGuard no_grad;
  auto t = target.parameters(), s = source.parameters();
  check_same(t, s, "hard_update");
  for (size_t i = 0; i < t.size(); ++i) t[i].copy_(s[i]);
  auto tb = target.buffers(), sb = source.buffers();
  check_same(tb, sb, "hard_update");
  for (size_t i = 0; i < tb.size(); ++i) tb[i].copy_(sb[i]);
}

void soft_update(torch::nn::Module& target, const torch::nn::Module& source, double tau) {
  c10::NoGradGuard no_grad;
  auto t = target.parameters(), s = source.parameters();
  check_same(t, s, "soft_update");
  for (size_t i = 0; i < t.size(); ++i) t[i].lerp_(s[i], tau);
}

}  // namespace vild::nets
