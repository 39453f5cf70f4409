#include "nets/value_net.h"

namespace vild::nets {

ValueNetImpl::ValueNetImpl(int64_t in_dim, std::vector<int64_t> hidden, Activation act) {
  mlp_ = register_module("mlp", Mlp(in_dim, std::move(hidden), act, 1));
}

at::Tensor ValueNetImpl::forward(const at::Tensor& obs) { return mlp_->forward(obs).squeeze(-1); }

}  // namespace vild::nets
