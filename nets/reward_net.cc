#include "nets/reward_net.h"

#include <ATen/Functions.h>

#include "vild/error.h"

namespace vild::nets {

RewardNetImpl::RewardNetImpl(int64_t obs_dim, int64_t act_dim, std::vector<int64_t> hidden,
                             Activation act, double clip)
    : obs_dim_(obs_dim), act_dim_(act_dim), clip_(clip) {
  VILD_CHECK(obs_dim > 0 && act_dim > 0, "reward net: dims must be positive, got obs_dim ",
             obs_dim, " act_dim ", act_dim);
  mlp_ = register_module("mlp", Mlp(obs_dim + act_dim, std::move(hidden), act, 1));
}

at::Tensor RewardNetImpl::logits(const at::Tensor& x) {
  VILD_CHECK(x.dim() == 2 && x.size(1) == obs_dim_ + act_dim_, "reward net: expected [B, ",
             obs_dim_ + act_dim_, "] rows of [s, a], got ", x.sizes(),
             "; check the demonstrations' dims against the env");
  return mlp_->forward(x).squeeze(1);
}

at::Tensor RewardNetImpl::logits(const at::Tensor& obs, const at::Tensor& act) {
  return logits(at::cat({obs, act}, 1));
}

at::Tensor RewardNetImpl::forward_shared_obs(const at::Tensor& obs, const at::Tensor& act) {
  VILD_CHECK(obs.dim() == 2 && obs.size(1) == obs_dim_ && act.dim() == 2 && act.size(1) == act_dim_,
             "reward net: expected obs [B, ", obs_dim_, "] and act [k B, ", act_dim_, "], got ",
             obs.sizes(), " and ", act.sizes());
  return transform(mlp_->forward_shared(obs, act).squeeze(1));
}

at::Tensor RewardNetImpl::transform(const at::Tensor& f) const {
  if (clip_ > 0) return clip_ * at::sigmoid(f);
  if (clip_ < 0) return -clip_ * at::tanh(f);
  return f;
}

at::Tensor RewardNetImpl::forward(const at::Tensor& x) { return transform(logits(x)); }

at::Tensor RewardNetImpl::forward(const at::Tensor& obs, const at::Tensor& act) {
  return transform(logits(obs, act));
}

}  // namespace vild::nets
