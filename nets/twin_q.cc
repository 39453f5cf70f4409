#include "nets/twin_q.h"

#include <ATen/Functions.h>

namespace vild::nets {

TwinQImpl::TwinQImpl(int64_t obs_dim, int64_t act_dim, std::vector<int64_t> hidden,
                     Activation act) {
  q1_ = register_module("q1", Mlp(obs_dim + act_dim, hidden, act, 1));
  q2_ = register_module("q2", Mlp(obs_dim + act_dim, hidden, act, 1));
}

QValues TwinQImpl::forward(const at::Tensor& obs, const at::Tensor& act) {
  at::Tensor x = at::cat({obs, act}, -1);
  return {q1_->forward(x).squeeze(-1), q2_->forward(x).squeeze(-1)};
}

at::Tensor TwinQImpl::q1(const at::Tensor& obs, const at::Tensor& act) {
  return q1_->forward(at::cat({obs, act}, -1)).squeeze(-1);
}

QValues TwinQImpl::forward_shared_obs(const at::Tensor& obs, const at::Tensor& act) {
  return {q1_->forward_shared(obs, act).squeeze(-1), q2_->forward_shared(obs, act).squeeze(-1)};
}

at::Tensor TwinQImpl::q1_shared_obs(const at::Tensor& obs, const at::Tensor& act) {
  return q1_->forward_shared(obs, act).squeeze(-1);
}

}  // namespace vild::nets
