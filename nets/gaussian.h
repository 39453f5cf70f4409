// nets/gaussian.h: the diagonal-Gaussian formulas of the reference (spec §0.2), as free functions.
#pragma once

#include <ATen/core/Tensor.h>

namespace vild::nets {

/// log-std is clamped to this range wherever it is produced (both parametrisations, spec §0.2)
constexpr double kLogStdMin = -20.0;
constexpr double kLogStdMax = 2.0;
/// the epsilon inside the tanh-squash correction log(1 - tanh(raw)^2 + eps)
constexpr double kTanhEps = 1e-8;

/// log N(x; mean, exp(log_std)) summed over the last dim: [..., d] -> [...]
at::Tensor gaussian_log_prob(const at::Tensor& x, const at::Tensor& mean,
                             const at::Tensor& log_std);

/// the same density at x = mean + exp(log_std) * eps, from the standard-normal noise eps
at::Tensor gaussian_log_prob_from_noise(const at::Tensor& eps, const at::Tensor& log_std);

/// sum_d log(1 - tanh(raw)^2 + 1e-8) over the last dim; log p(tanh(raw)) = log N(raw) - this
at::Tensor tanh_log_det(const at::Tensor& raw);

/// entropy of a diagonal Gaussian, sum_d (1/2 + 1/2 log 2 pi + log sigma_d), over the last dim
at::Tensor gaussian_entropy(const at::Tensor& log_std);

}  // namespace vild::nets
