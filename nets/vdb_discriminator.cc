#include "nets/vdb_discriminator.h"

#include <ATen/Functions.h>

#include "nets/linear.h"
#include "vild/error.h"

namespace vild::nets {

VdbDiscriminatorImpl::VdbDiscriminatorImpl(int64_t obs_dim, int64_t act_dim,
                                           std::vector<int64_t> hidden, Activation act,
                                           int64_t z_dim)
    : obs_dim_(obs_dim), act_dim_(act_dim), z_dim_(z_dim) {
  VILD_CHECK(obs_dim > 0 && act_dim > 0 && z_dim > 0,
             "VDB discriminator: dims must be positive, got obs_dim ", obs_dim, " act_dim ",
             act_dim, " z_dim ", z_dim);
  trunk_ = register_module("trunk", Mlp(obs_dim + act_dim, hidden, act, 0));
  const int64_t h = trunk_->out_features();
  mean_head_ = register_module("z_mean", torch::nn::Linear(h, z_dim));
  logstd_head_ = register_module("z_logstd", torch::nn::Linear(h, z_dim));
  score_head_ = register_module("score", torch::nn::Linear(z_dim, 1));
  init_output_head(mean_head_);
  init_output_head(logstd_head_);
  init_output_head(score_head_);
}

std::pair<at::Tensor, at::Tensor> VdbDiscriminatorImpl::encode(const at::Tensor& x) {
  VILD_CHECK(x.dim() == 2 && x.size(1) == obs_dim_ + act_dim_, "VDB discriminator: expected [B, ",
             obs_dim_ + act_dim_, "] rows of [s, a], got ", x.sizes());
  const at::Tensor h = trunk_->forward(x);
  return {linear(h, mean_head_), linear(h, logstd_head_)};
}

at::Tensor VdbDiscriminatorImpl::score(const at::Tensor& z) {
  return linear(z, score_head_).squeeze(1);
}

VdbOutput VdbDiscriminatorImpl::forward(const at::Tensor& x, at::Generator& gen) {
  auto [mean, logstd] = encode(x);
  const at::Tensor eps = at::randn(mean.sizes(), gen, mean.options());
  return {score(mean + at::exp(logstd) * eps), mean, logstd};
}

at::Tensor VdbDiscriminatorImpl::score_mean(const at::Tensor& x) { return score(encode(x).first); }

}  // namespace vild::nets
