#include "vild/tensor_bridge.h"

#include <ATen/Functions.h>
#include <torch/csrc/autograd/generated/variable_factories.h>

#include <cstring>

#include "vild/error.h"

namespace vild {

namespace {
at::TensorOptions float_options() { return at::TensorOptions().dtype(at::kFloat); }

void check_dims(const void* data, int64_t rows, int64_t cols) {
  VILD_CHECK(rows >= 0 && cols >= 0, "view_rows: shape must be non-negative, got [", rows, ", ",
             cols, "] (pass the row and column counts of the buffer)");
  VILD_CHECK(data != nullptr || rows * cols == 0, "view_rows: null data for a non-empty view of [",
             rows, ", ", cols, "] (pass the buffer's data pointer)");
}
}  // namespace

at::Tensor view_rows(float* data, int64_t rows, int64_t cols) {
  check_dims(data, rows, cols);
  return torch::from_blob(data, {rows, cols}, float_options());
}

at::Tensor view_rows(const float* data, int64_t rows, int64_t cols) {
  return view_rows(const_cast<float*>(data), rows, cols);
}

at::Tensor view_vector(float* data, int64_t n) {
  check_dims(data, n, 1);
  return torch::from_blob(data, {n}, float_options());
}

at::Tensor view_vector(const float* data, int64_t n) {
  return view_vector(const_cast<float*>(data), n);
}

void copy_to(const at::Tensor& t, float* out, int64_t out_size) {
  VILD_CHECK(t.defined(), "copy_to: the tensor is undefined (pass a computed tensor)");
  VILD_CHECK(t.numel() == out_size, "copy_to: tensor has ", t.numel(),
             " elements but the output buffer holds ", out_size,
             " floats (size the buffer as the tensor, e.g. num_envs * act_dim)");
  if (out_size == 0) return;
  // fast path: one memcpy from a contiguous float32 tensor
  if (t.scalar_type() == at::kFloat && t.is_contiguous() && t.device().is_cpu()) {
    std::memcpy(out, t.data_ptr<float>(), static_cast<size_t>(out_size) * sizeof(float));
    return;
  }
  // general path: let torch convert and scatter into a view of the output
  view_vector(out, out_size).copy_(t.reshape({-1}));
}

std::vector<float> to_vector(const at::Tensor& t) {
  std::vector<float> out(static_cast<size_t>(t.defined() ? t.numel() : 0));
  if (!out.empty()) copy_to(t, out.data(), static_cast<int64_t>(out.size()));
  return out;
}

}  // namespace vild
