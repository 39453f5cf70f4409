#include "nets/module_utils.h"

#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Functions.h>
#include <c10/core/GradMode.h>
#include <c10/util/string_utils.h>
#include <torch/optim/adam.h>

#include <immintrin.h>
#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "vild/error.h"

namespace vild::nets {

GlobalRngGuard::GlobalRngGuard() : state_(at::detail::getDefaultCPUGenerator().get_state()) {}
GlobalRngGuard::~GlobalRngGuard() {
  at::Generator gen = at::detail::getDefaultCPUGenerator();
  gen.set_state(state_);
}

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

namespace {

// the element-wise arithmetic of torch::optim::Adam::step (libtorch 1.13) for float32:
//   exp_avg.mul_(b1).add_(g, 1 - b1); exp_avg_sq.mul_(b2).addcmul_(g, g, 1 - b2);
//   denom = (exp_avg_sq.sqrt() / sqrt(bc2)).add_(eps); p.addcdiv_(exp_avg, denom, -lr / bc1)
// every scalar is rounded to float as ATen does; fp contraction is off so that each product
// and sum is rounded as in the separate kernels (add_ with alpha is an fmadd in ATen's kernel)
struct AdamScalars {
  float b1, a1, b2, a2, sqrt_bc2, eps, neg_step, wd;
};

#define VILD_ADAM_BODY                                        \
  for (int64_t i = 0; i < n; ++i) {                           \
    float gi = g[i];                                          \
    if (c.wd != 0.0f) gi = std::fma(p[i], c.wd, gi);          \
    m[i] = std::fma(gi, c.a1, m[i] * c.b1);                   \
    v[i] = v[i] * c.b2 + c.a2 * gi * gi;                      \
    const float denom = std::sqrt(v[i]) / c.sqrt_bc2 + c.eps; \
    p[i] = p[i] + c.neg_step * m[i] / denom;                  \
  }

// The AVX2 kernel is the same arithmetic in intrinsics, 8 floats per instruction (GCC leaves the
// macro's loop scalar: the weight-decay branch and std::fma, which does not inline into a
// target("fma") function, count as control flow); every operation is the correctly rounded one
// of the scalar body, so both kernels give the same bits (no contraction of a product and a sum
// into an fma, as in the scalar body).
#define VILD_AVX2 __attribute__((target("avx2,fma"), optimize("fp-contract=off")))
VILD_AVX2 inline void adam_lanes(float* p, const float* g, float* m, float* v,
                                 const AdamScalars& c) {
  const __m256 pi = _mm256_loadu_ps(p);
  __m256 gi = _mm256_loadu_ps(g);
  if (c.wd != 0.0f) gi = _mm256_fmadd_ps(pi, _mm256_set1_ps(c.wd), gi);
  const __m256 mi = _mm256_fmadd_ps(gi, _mm256_set1_ps(c.a1),
                                    _mm256_mul_ps(_mm256_loadu_ps(m), _mm256_set1_ps(c.b1)));
  const __m256 vi = _mm256_add_ps(_mm256_mul_ps(_mm256_loadu_ps(v), _mm256_set1_ps(c.b2)),
                                  _mm256_mul_ps(_mm256_mul_ps(_mm256_set1_ps(c.a2), gi), gi));
  const __m256 denom = _mm256_add_ps(
      _mm256_div_ps(_mm256_sqrt_ps(vi), _mm256_set1_ps(c.sqrt_bc2)), _mm256_set1_ps(c.eps));
  const __m256 step = _mm256_div_ps(_mm256_mul_ps(_mm256_set1_ps(c.neg_step), mi), denom);
  _mm256_storeu_ps(m, mi);
  _mm256_storeu_ps(v, vi);
  _mm256_storeu_ps(p, _mm256_add_ps(pi, step));
}

VILD_AVX2 void adam_kernel_avx2(float* p, const float* g, float* m, float* v, int64_t n,
                                AdamScalars c) {
  int64_t i = 0;
  for (; i + 8 <= n; i += 8) adam_lanes(p + i, g + i, m + i, v + i, c);
  if (i < n) {  // the tail through the same lanes, zero-padded
    float buf[4][8] = {};
    const int64_t r = n - i;
    std::copy(p + i, p + n, buf[0]);
    std::copy(g + i, g + n, buf[1]);
    std::copy(m + i, m + n, buf[2]);
    std::copy(v + i, v + n, buf[3]);
    adam_lanes(buf[0], buf[1], buf[2], buf[3], c);
    std::copy(buf[0], buf[0] + r, p + i);
    std::copy(buf[2], buf[2] + r, m + i);
    std::copy(buf[3], buf[3] + r, v + i);
  }
}
#undef VILD_AVX2

__attribute__((optimize("fp-contract=off", "no-math-errno"))) void adam_kernel_generic(
    float* __restrict p, const float* __restrict g, float* __restrict m, float* __restrict v,
    int64_t n, AdamScalars c) {
  VILD_ADAM_BODY
}
#undef VILD_ADAM_BODY

void adam_kernel(float* p, const float* g, float* m, float* v, int64_t n, const AdamScalars& c) {
  static const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  if (avx2) {
    adam_kernel_avx2(p, g, m, v, n, c);
  } else {
    adam_kernel_generic(p, g, m, v, n, c);
  }
}

bool fusable(const at::Tensor& t) {
  return t.defined() && t.scalar_type() == at::kFloat && t.device().is_cpu() && t.is_contiguous();
}

}  // namespace

namespace {
// the state torch's Adam creates on a parameter's first step: step 0, zero moments
template <class States>
auto add_adam_state(States& states, const std::string& key, const at::Tensor& p) {
  auto st = std::make_unique<torch::optim::AdamParamState>();
  st->step(0);
  st->exp_avg(at::zeros_like(p, at::MemoryFormat::Preserve));
  st->exp_avg_sq(at::zeros_like(p, at::MemoryFormat::Preserve));
  return states.emplace(key, std::move(st)).first;
}

// adam_step's work; only != nullptr: just those parameters (states must exist, see adam_prepare)
void adam_step_impl(torch::optim::Adam& optim, const std::vector<at::Tensor>* only) {
  c10::NoGradGuard no_grad;
  auto& states = optim.state();
  for (auto& group : optim.param_groups()) {
    auto& options = static_cast<torch::optim::AdamOptions&>(group.options());
    bool fused = !options.amsgrad();
    for (const auto& p : group.params()) {
      if (!fusable(p) || (p.grad().defined() && !fusable(p.grad()))) fused = false;
    }
    if (!fused) {
      VILD_CHECK(only == nullptr,
                 "nets::adam_step on a subset of the parameters needs float32 "
                 "contiguous parameters and gradients and no amsgrad");
      optim.step();
      return;
    }
  }
  for (auto& group : optim.param_groups()) {
    auto& options = static_cast<torch::optim::AdamOptions&>(group.options());
    const double beta1 = std::get<0>(options.betas()), beta2 = std::get<1>(options.betas());
    for (auto& p : group.params()) {
      const at::Tensor& grad = p.grad();
      if (!grad.defined()) continue;
      if (only != nullptr && std::none_of(only->begin(), only->end(),
                                          [&](const at::Tensor& t) { return t.is_same(p); })) {
        continue;
      }
      const std::string key = c10::guts::to_string(p.unsafeGetTensorImpl());
      auto it = states.find(key);
      if (it == states.end()) {
        VILD_CHECK(only == nullptr,
                   "nets::adam_step on a subset: a parameter has no Adam state "
                   "yet (call nets::adam_prepare first)");
        it = add_adam_state(states, key, p);
      }
      auto& st = static_cast<torch::optim::AdamParamState&>(*it->second);
      at::Tensor& m = st.exp_avg();
      at::Tensor& v = st.exp_avg_sq();
      if (!fusable(m) || !fusable(v)) {
        m = m.contiguous();
        v = v.contiguous();
      }
      st.step(st.step() + 1);
      const double bc1 = 1 - std::pow(beta1, st.step());
      const double bc2 = 1 - std::pow(beta2, st.step());
      const double step_size = options.lr() / bc1;
      const AdamScalars c{
          static_cast<float>(beta1),          static_cast<float>(1 - beta1),
          static_cast<float>(beta2),          static_cast<float>(1 - beta2),
          static_cast<float>(std::sqrt(bc2)), static_cast<float>(options.eps()),
          static_cast<float>(-step_size),     static_cast<float>(options.weight_decay())};
      adam_kernel(p.data_ptr<float>(), grad.data_ptr<float>(), m.data_ptr<float>(),
                  v.data_ptr<float>(), p.numel(), c);
    }
  }
}
}  // namespace

void adam_step(torch::optim::Adam& optim) { adam_step_impl(optim, nullptr); }

void adam_step(torch::optim::Adam& optim, const std::vector<at::Tensor>& params) {
  adam_step_impl(optim, &params);
}

void adam_prepare(torch::optim::Adam& optim) {
  auto& states = optim.state();
  for (auto& group : optim.param_groups()) {
    for (auto& p : group.params()) {
      const std::string key = c10::guts::to_string(p.unsafeGetTensorImpl());
      if (states.find(key) == states.end()) add_adam_state(states, key, p);
    }
  }
}

}  // namespace vild::nets
