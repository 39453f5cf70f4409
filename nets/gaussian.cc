#include "nets/gaussian.h"

#include <ATen/Functions.h>
#include <ATen/TensorOperators.h>

#include <cmath>

namespace vild::nets {

namespace {
const double kHalfLog2Pi = 0.5 * std::log(2.0 * M_PI);
}  // namespace

at::Tensor gaussian_log_prob(const at::Tensor& x, const at::Tensor& mean,
                             const at::Tensor& log_std) {
  // spec §0.2: sum_d [ -(x-mu)^2 / (2 sigma^2) - 1/2 log 2pi - log sigma ]
  at::Tensor z = (x - mean) * at::exp(-log_std);
  return (-0.5 * z.square() - log_std).sum(-1) - kHalfLog2Pi * static_cast<double>(x.size(-1));
}

at::Tensor gaussian_log_prob_from_noise(const at::Tensor& eps, const at::Tensor& log_std) {
  return (-0.5 * eps.square() - log_std).sum(-1) - kHalfLog2Pi * static_cast<double>(eps.size(-1));
}

at::Tensor tanh_log_det(const at::Tensor& raw) {
  return at::log(1.0 - at::tanh(raw).square() + kTanhEps).sum(-1);
}

at::Tensor gaussian_entropy(const at::Tensor& log_std) {
  return (log_std + (0.5 + kHalfLog2Pi)).sum(-1);
}

}  // namespace vild::nets
