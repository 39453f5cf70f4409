#include "algorithms/rl/gae.h"

#include <ATen/Functions.h>
#include <ATen/TensorOperators.h>

#include "vild/error.h"

namespace vild::algo {

namespace {
at::Tensor as_float_vector(const at::Tensor& t, const char* name, int64_t n) {
  VILD_CHECK(t.defined() && t.dim() == 1 && t.size(0) == n, "compute_gae: ", name, " must be a [",
             n, "] vector, got ",
             t.defined() ? c10::str(t.sizes()) : std::string("an undefined tensor"));
  return t.detach().to(at::kFloat).contiguous();
}
}  // namespace

at::Tensor normalize_advantages(const at::Tensor& advantages) {
  if (advantages.numel() < 2) return advantages - advantages.mean();
  return (advantages - advantages.mean()) / (advantages.std() + 1e-8);
}

GaeResult compute_gae(const at::Tensor& rewards, const at::Tensor& values,
                      const at::Tensor& next_values, const at::Tensor& terminated,
                      const at::Tensor& truncated, const GaeOptions& options) {
  VILD_CHECK(rewards.defined() && rewards.dim() == 1, "compute_gae: rewards must be a [N] vector");
  const int64_t n = rewards.size(0);
  at::Tensor r = as_float_vector(rewards, "rewards", n);
  at::Tensor v = as_float_vector(values, "values", n);
  at::Tensor term = as_float_vector(terminated, "terminated", n);
  at::Tensor trunc = as_float_vector(truncated, "truncated", n);
  at::Tensor nv;
  if (options.bootstrap) nv = as_float_vector(next_values, "next_values", n);
  const float* pr = r.data_ptr<float>();
  const float* pv = v.data_ptr<float>();
  const float* pt = term.data_ptr<float>();
  const float* pu = trunc.data_ptr<float>();
  const float* pn = options.bootstrap ? nv.data_ptr<float>() : nullptr;

  at::Tensor adv = at::empty({n}, at::kFloat);
  float* pa = adv.data_ptr<float>();
  // spec §3.1: backward pass, V_next and A_next start at 0, masks cut at every episode end
  const double g = options.gamma, gl = options.gamma * options.lambda;
  double a_next = 0.0;
  for (int64_t i = n - 1; i >= 0; --i) {
    const bool ended = pt[i] != 0.0f || pu[i] != 0.0f;
    const bool cont = !ended && i < n - 1;
    double v_next = 0.0;
    if (cont) {
      v_next = pv[i + 1];
    } else if (options.bootstrap && pt[i] == 0.0f) {
      v_next = pn[i];  // truncated (or the batch ends mid-episode): bootstrap from V(s')
    }
    const double delta = pr[i] + g * v_next - pv[i];
    const double a = delta + (cont ? gl * a_next : 0.0);
    pa[i] = static_cast<float>(a);
    a_next = a;
  }
  GaeResult out;
  out.returns = adv + v;
  out.advantages = options.normalize ? normalize_advantages(adv) : adv;
  return out;
}

}  // namespace vild::algo
