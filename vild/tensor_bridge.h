// vild/tensor_bridge.h: zero-copy torch views over float arrays, and copies back out.
//
// The envs are torch-free and write into plain row-major float buffers (envs::Batch); these
// helpers are the only place where such buffers become tensors. Views alias the caller's memory:
// the array must outlive the tensor and must not be reallocated while the view is in use.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <vector>

namespace vild {

/// a [rows, cols] float32 tensor viewing `data` (no copy). The view is writable through torch;
/// the const overload exists for read-only callers, who must not write through the view.
at::Tensor view_rows(float* data, int64_t rows, int64_t cols);
at::Tensor view_rows(const float* data, int64_t rows, int64_t cols);

/// a [n] float32 tensor viewing `data` (no copy)
at::Tensor view_vector(float* data, int64_t n);
at::Tensor view_vector(const float* data, int64_t n);

/// copies a float tensor (any shape, any strides, any float dtype) into `out`, which holds
/// exactly t.numel() floats; throws vild::Error if the sizes differ
void copy_to(const at::Tensor& t, float* out, int64_t out_size);

/// copies a tensor's elements (converted to float32, row-major) into a new vector
std::vector<float> to_vector(const at::Tensor& t);

}  // namespace vild
