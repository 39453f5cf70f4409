#include "nets/posterior.h"

#include <ATen/Functions.h>

#include "nets/gaussian.h"
#include "nets/linear.h"
#include "vild/error.h"

namespace vild::nets {

PosteriorImpl::PosteriorImpl(const PosteriorOptions& o) : options_(o) {
  VILD_CHECK(o.obs_dim() > 0 && o.act_dim() > 0 && o.num_demonstrators() > 0,
             "posterior: dims and the number of demonstrators must be positive, got obs_dim ",
             o.obs_dim(), " act_dim ", o.act_dim(), " K ", o.num_demonstrators());
  VILD_CHECK(!o.hidden().empty(), "posterior: at least one hidden layer is needed");
  trunk_ = register_module("trunk", Mlp(o.obs_dim() + o.act_dim(), o.hidden(), o.activation(), 0));
  const int64_t h = o.hidden().back(), kd = o.num_demonstrators() * o.act_dim();
  // K heads Linear(h -> d_a) stacked in one layer: each head's default init has fan_in h, as
  // separate layers would, then the reference's 0.1 head scaling (spec §0.1)
  mean_heads_ = register_module("mean_heads", torch::nn::Linear(h, kd));
  init_output_head(mean_heads_);
  if (o.std_mode() == StdMode::kStateDependent) {
    log_std_heads_ = register_module("log_std_heads", torch::nn::Linear(h, kd));
    init_output_head(log_std_heads_);
  } else {
    log_std_ = register_parameter(
        "log_std", at::full({o.num_demonstrators(), o.act_dim()}, o.log_std_init(), at::kFloat));
  }
}

GaussianParams PosteriorImpl::forward(const at::Tensor& obs, const at::Tensor& u,
                                      const at::Tensor& ids) {
  const int64_t k = options_.num_demonstrators(), d = options_.act_dim();
  VILD_CHECK(obs.dim() == 2 && obs.size(1) == options_.obs_dim() && u.dim() == 2 &&
                 u.size(1) == d && ids.dim() == 1 && ids.size(0) == obs.size(0) &&
                 u.size(0) == obs.size(0),
             "posterior: expected obs [B, ", options_.obs_dim(), "], u [B, ", d,
             "], ids [B]; got ", obs.sizes(), ", ", u.sizes(), ", ", ids.sizes());
  const at::Tensor h = trunk_->forward(at::cat({obs, u}, 1));
  GaussianParams p;
  // each row through its demonstrator's heads only (the reference evaluates all K, then gathers)
  p.mean = fast_tanh(selected_linear(h, ids, mean_heads_->weight, mean_heads_->bias, k));
  if (options_.std_mode() == StdMode::kStateDependent) {
    p.log_std = at::clamp(selected_linear(h, ids, log_std_heads_->weight, log_std_heads_->bias, k),
                          kLogStdMin, kLogStdMax);
  } else {
    p.log_std = at::clamp(log_std_.index_select(0, ids), kLogStdMin, kLogStdMax);
  }
  return p;
}

PolicySample PosteriorImpl::sample(const at::Tensor& obs, const at::Tensor& u,
                                   const at::Tensor& ids, bool antithetic,
                                   c10::optional<at::Generator> gen) {
  GaussianParams p = forward(obs, u, ids);
  at::Tensor eps = at::randn(p.mean.sizes(), std::move(gen), p.mean.options());
  at::Tensor noise = at::exp(p.log_std) * eps;
  at::Tensor lp = gaussian_log_prob_from_noise(eps, p.log_std);
  PolicySample s;
  if (antithetic) {
    s.raw = at::cat({p.mean + noise, p.mean - noise}, 0);
    lp = at::cat({lp, lp}, 0);
  } else {
    s.raw = p.mean + noise;
  }
  s.action = fast_tanh(s.raw);
  s.log_prob = lp - tanh_log_det(s.raw);
  s.mean = p.mean;
  s.log_std = p.log_std;
  return s;
}

}  // namespace vild::nets
