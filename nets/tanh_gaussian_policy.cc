#include "nets/tanh_gaussian_policy.h"

#include <ATen/Functions.h>

#include "nets/gaussian.h"

namespace vild::nets {

namespace {
constexpr double kAtanhClamp = 1.0 - 1e-6;

// squashes a Gaussian draw: action = tanh(raw), log p -= sum log(1 - tanh(raw)^2 + 1e-8)
PolicySample squash(PolicySample s) {
  s.action = at::tanh(s.raw);
  s.log_prob = s.log_prob - tanh_log_det(s.raw);
  return s;
}
}  // namespace

GaussianPolicyOptions tanh_gaussian_options(int64_t obs_dim, int64_t act_dim) {
  return GaussianPolicyOptions(obs_dim, act_dim)
      .std_mode(StdMode::kStateDependent)
      .activation(Activation::kRelu);
}

TanhGaussianPolicyImpl::TanhGaussianPolicyImpl(const GaussianPolicyOptions& options) {
  gaussian_ = register_module("gaussian", GaussianPolicy(options));
}

PolicySample TanhGaussianPolicyImpl::sample(const at::Tensor& obs,
                                            c10::optional<at::Generator> gen) {
  return squash(gaussian_->sample_full(obs, false, std::move(gen)));
}

at::Tensor TanhGaussianPolicyImpl::sample_action(const at::Tensor& obs,
                                                 c10::optional<at::Generator> gen) {
  return at::tanh(gaussian_->sample_action(obs, std::move(gen)));
}

PolicySample TanhGaussianPolicyImpl::sample_full(const at::Tensor& obs, bool antithetic,
                                                 c10::optional<at::Generator> gen) {
  return squash(gaussian_->sample_full(obs, antithetic, std::move(gen)));
}

PolicySample TanhGaussianPolicyImpl::sample_full_from_noise(const at::Tensor& obs, bool antithetic,
                                                            const at::Tensor& eps) {
  return squash(gaussian_->sample_full_from_noise(obs, antithetic, eps));
}

at::Tensor TanhGaussianPolicyImpl::log_prob_raw(const at::Tensor& obs, const at::Tensor& raw) {
  GaussianParams p = gaussian_->forward(obs);
  return gaussian_log_prob(raw, p.mean, p.log_std) - tanh_log_det(raw);
}

at::Tensor TanhGaussianPolicyImpl::log_prob(const at::Tensor& obs, const at::Tensor& act) {
  return log_prob_raw(obs, at::atanh(at::clamp(act, -kAtanhClamp, kAtanhClamp)));
}

at::Tensor TanhGaussianPolicyImpl::greedy_action(const at::Tensor& obs) {
  ExactTorchOpsGuard exact;  // the exported policy's arithmetic (nets/torchscript_export.cc)
  return at::tanh(gaussian_->forward(obs).mean);
}

}  // namespace vild::nets
