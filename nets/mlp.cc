#include "nets/mlp.h"

#include <torch/nn/init.h>

#include <ATen/ops/relu.h>
#include <ATen/ops/tanh.h>
#include <c10/core/GradMode.h>

#include "vild/error.h"

namespace vild::nets {

Activation parse_activation(const std::string& name) {
  if (name == "tanh") return Activation::kTanh;
  if (name == "relu") return Activation::kRelu;
  throw Error(detail::concat("unknown activation '", name, "' (expected 'tanh' or 'relu')"));
}

std::string to_string(Activation act) { return act == Activation::kTanh ? "tanh" : "relu"; }

at::Tensor apply_activation(const at::Tensor& x, Activation act) {
  return act == Activation::kTanh ? at::tanh(x) : at::relu(x);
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
    layers_.push_back(register_module("l" + std::to_string(i), torch::nn::Linear(width, hidden[i])));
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

at::Tensor MlpImpl::forward(const at::Tensor& x) {
  at::Tensor h = x;
  for (auto& l : layers_) h = apply_activation(l->forward(h), act_);
  return head_ ? head_->forward(h) : h;
}

}  // namespace vild::nets
