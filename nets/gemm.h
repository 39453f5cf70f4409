// nets/gemm.h: float32 matrix products for the hand-written forward/backward passes (TRPO's
// Fisher product and value regression, SAC's analytic update) and for the autograd graphs'
// Linear layers (nets/linear.h). On CPUs with AVX-512 or AVX2/FMA
// they run Eigen's GEMM compiled for that instruction set (nets/gemm_kernel.inc, selected at run
// time); elsewhere, or for layouts it does not take, torch's at::mm. Single-threaded and
// deterministic: the same inputs give the same bits on any thread.
//
// Why: Debian's OpenBLAS (used by libtorch) is slower on these small shapes and serialises
// concurrent calls from two threads; Eigen's kernel lets two threads run side by side. The
// measured rates are in docs/training.md ("RL trainers: speed paths").
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <string>

namespace vild::nets {

/// out = a b (accumulate: out += a b). a [m, k], b [k, n], out [m, n]: 2-D float32 CPU tensors;
/// a and b may be transposed views (t() of a contiguous tensor); out must have unit column
/// stride (else the product goes through a temporary).
void gemm_out(const at::Tensor& out, const at::Tensor& a, const at::Tensor& b,
              bool accumulate = false);
/// c = a b (accumulate: c += a b) on raw float buffers, each matrix with unit stride along its
/// rows: a [m, k] with leading dimension lda (ta: a is stored as its transpose [k, m]), b [k, n]
/// likewise (tb), c [m, n] row-major with leading dimension ldc. The kernel of gemm_out, for
/// callers that multiply many sub-blocks of one buffer (no tensor per block)
void gemm_raw(int64_t m, int64_t n, int64_t k, const float* a, int64_t lda, bool ta, const float* b,
              int64_t ldb, bool tb, float* c, int64_t ldc, bool accumulate);
/// a b as a new contiguous tensor
at::Tensor mm(const at::Tensor& a, const at::Tensor& b);
/// bias + a b with bias [n] added to every row (at::addmm(bias, a, b))
at::Tensor addmm(const at::Tensor& bias, const at::Tensor& a, const at::Tensor& b);
/// "avx512", "avx2" or "aten": the kernel gemm_out uses on this CPU (the environment variable
/// VILD_GEMM=aten selects at::mm everywhere, e.g. to compare; VILD_GEMM=avx2 the AVX2 kernel
/// on an AVX-512 CPU, whose kernel rounds differently)
std::string gemm_kernel_name();

}  // namespace vild::nets
