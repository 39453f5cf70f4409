#include "nets/mlp.h"

#include <ATen/Functions.h>
#include <ATen/TensorOperators.h>
#include <ATen/ops/relu.h>
#include <ATen/ops/tanh.h>
#include <c10/core/GradMode.h>
#include <torch/csrc/autograd/custom_function.h>
#include <torch/nn/init.h>

#include <Eigen/Core>
#include <immintrin.h>
#include <algorithm>
#include <cmath>

#include "nets/linear.h"
#include "vild/error.h"

namespace vild::nets {

namespace {

// this libtorch build evaluates at::tanh element by element (~2 ns per float, 20x a multiply).
// Eigen's rational approximation (generic_fast_tanh_float: a couple of ulp) is used instead: an
// AVX2/FMA loop when the CPU has them (8 floats per instruction), Eigen's SSE packets otherwise.
// The loop is written in intrinsics: GCC leaves the plain loop scalar (with -ftrapping-math it
// cannot if-convert the division, and std::fma does not inline into a target("fma") function).
// Each lane computes exactly what the scalar formula does (the same fmas, correctly rounded
// min/max/div), so the result does not depend on where a float sits in the tensor.
#define VILD_AVX2 __attribute__((target("avx2,fma")))
// x2 * acc + c, fused (std::fma's rounding)
VILD_AVX2 inline __m256 fma_step(__m256 x2, __m256 acc, float c) {
  return _mm256_fmadd_ps(x2, acc, _mm256_set1_ps(c));
}

VILD_AVX2 inline __m256 tanh_avx2_lanes(__m256 a) {
  const __m256 bound = _mm256_set1_ps(7.99881172180175781f);
  // std::max(std::min(a, bound), -bound), NaN passing through as there
  const __m256 x = _mm256_max_ps(_mm256_set1_ps(-7.99881172180175781f), _mm256_min_ps(bound, a));
  const __m256 x2 = _mm256_mul_ps(x, x);
  __m256 p = fma_step(x2, _mm256_set1_ps(-2.76076847742355e-16f), 2.00018790482477e-13f);
  p = fma_step(x2, p, -8.60467152213735e-11f);
  p = fma_step(x2, p, 5.12229709037114e-08f);
  p = fma_step(x2, p, 1.48572235717979e-05f);
  p = fma_step(x2, p, 6.37261928875436e-04f);
  p = fma_step(x2, p, 4.89352455891786e-03f);
  p = _mm256_mul_ps(x, p);
  __m256 q = fma_step(x2, _mm256_set1_ps(1.19825839466702e-06f), 1.18534705686654e-04f);
  q = fma_step(x2, q, 2.26843463243900e-03f);
  q = fma_step(x2, q, 4.89352518554385e-03f);
  // |a| < 0.0004: x itself (the ordered compare is false for NaN, which goes through p / q)
  const __m256 abs_a = _mm256_andnot_ps(_mm256_set1_ps(-0.0f), a);
  const __m256 small = _mm256_cmp_ps(abs_a, _mm256_set1_ps(0.0004f), _CMP_LT_OQ);
  return _mm256_blendv_ps(_mm256_div_ps(p, q), x, small);
}

VILD_AVX2 void tanh_avx2(const float* in, float* out, int64_t n) {
  int64_t i = 0;
  for (; i + 8 <= n; i += 8) _mm256_storeu_ps(out + i, tanh_avx2_lanes(_mm256_loadu_ps(in + i)));
  if (i < n) {  // the tail through the same lanes, zero-padded
    alignas(32) float buf[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    std::copy(in + i, in + n, buf);
    _mm256_store_ps(buf, tanh_avx2_lanes(_mm256_load_ps(buf)));
    std::copy(buf, buf + (n - i), out + i);
  }
}

#undef VILD_AVX2

bool cpu_has_avx2_fma() {
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
}

at::Tensor eigen_tanh(const at::Tensor& x) {
  at::Tensor xc = x.contiguous();
  at::Tensor y = at::empty_like(xc);
  if (cpu_has_avx2_fma()) {
    tanh_avx2(xc.data_ptr<float>(), y.data_ptr<float>(), xc.numel());
    return y;
  }
  const Eigen::Index n = static_cast<Eigen::Index>(xc.numel());
  Eigen::Map<Eigen::ArrayXf>(y.data_ptr<float>(), n) =
      Eigen::Map<const Eigen::ArrayXf>(xc.data_ptr<float>(), n).tanh();
  return y;
}

// autograd wrapper: d tanh(x) = 1 - tanh(x)^2, from the saved output
struct EigenTanh : public torch::autograd::Function<EigenTanh> {
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& x) {
    at::Tensor y = eigen_tanh(x);
    ctx->save_for_backward({y});
    return y;
  }
  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad) {
    at::Tensor y = ctx->get_saved_variables()[0];
    return {grad[0] * (1.0 - y.square())};
  }
};

}  // namespace

namespace {
thread_local bool exact_ops = false;
}  // namespace

ExactTorchOpsGuard::ExactTorchOpsGuard() : previous_(exact_ops) { exact_ops = true; }
ExactTorchOpsGuard::~ExactTorchOpsGuard() { exact_ops = previous_; }
bool exact_torch_ops() { return exact_ops; }

at::Tensor fast_tanh(const at::Tensor& x) {
  if (exact_ops || x.scalar_type() != at::kFloat || !x.device().is_cpu() || x.numel() == 0) {
    return at::tanh(x);
  }
  if (c10::GradMode::is_enabled() && x.requires_grad()) return EigenTanh::apply(x);
  return eigen_tanh(x);
}

Activation parse_activation(const std::string& name) {
  if (name == "tanh") return Activation::kTanh;
  if (name == "relu") return Activation::kRelu;
  throw Error(detail::concat("unknown activation '", name, "' (expected 'tanh' or 'relu')"));
}

std::string to_string(Activation act) { return act == Activation::kTanh ? "tanh" : "relu"; }

at::Tensor apply_activation(const at::Tensor& x, Activation act) {
  return act == Activation::kTanh ? fast_tanh(x) : at::relu(x);
}

void init_output_head(torch::nn::Linear& layer) {
  c10::NoGradGuard no_grad;
  layer->weight.mul_(0.1);
  layer->bias.zero_();
}

MlpImpl::MlpImpl(int64_t in_dim, std::vector<int64_t> hidden, Activation act, int64_t out_dim)
    : in_dim_(in_dim), act_(act) {
  VILD_CHECK(in_dim >= 1, "Mlp: input width must be >= 1, got ", in_dim);
  int64_t width = in_dim;
  for (size_t i = 0; i < hidden.size(); ++i) {
    VILD_CHECK(hidden[i] >= 1, "Mlp: hidden width ", i, " must be >= 1, got ", hidden[i],
               " (e.g. --hidden 100,100)");
    layers_.push_back(
        register_module("l" + std::to_string(i), torch::nn::Linear(width, hidden[i])));
    width = hidden[i];
  }
  if (out_dim > 0) {
    head_ = register_module("head", torch::nn::Linear(width, out_dim));
    init_output_head(head_);
  }
}

int64_t MlpImpl::out_features() const {
  if (head_) return head_->options.out_features();
  return layers_.empty() ? in_dim_ : layers_.back()->options.out_features();
}

at::Tensor MlpImpl::forward_shared(const at::Tensor& shared, const at::Tensor& rows) {
  const int64_t b = shared.size(0), s = shared.size(1), r = rows.size(1);
  VILD_CHECK(b > 0 && rows.size(0) % b == 0 && s + r == in_dim_, "Mlp::forward_shared: shared ",
             shared.sizes(), " and rows ", rows.sizes(), " do not split an input of width ",
             in_dim_, " into k repeats");
  const int64_t k = rows.size(0) / b;
  const torch::nn::Linear& first = layers_.empty() ? head_ : layers_.front();
  const at::Tensor& w = first->weight;
  at::Tensor zs = nets::linear(shared, w.narrow(1, 0, s), first->bias);  // [B, H]
  at::Tensor zr = nets::linear(rows, w.narrow(1, s, r), at::Tensor());     // [k B, H]
  at::Tensor z = (zr.view({k, b, -1}) + zs).view({k * b, -1});
  if (layers_.empty()) return z;
  at::Tensor h = apply_activation(z, act_);
  for (size_t i = 1; i < layers_.size(); ++i) h = apply_activation(linear(h, layers_[i]), act_);
  return head_ ? linear(h, head_) : h;
}

at::Tensor MlpImpl::forward(const at::Tensor& x) {
  at::Tensor h = x;
  for (auto& l : layers_) h = apply_activation(linear(h, l), act_);
  return head_ ? linear(h, head_) : h;
}

}  // namespace vild::nets
