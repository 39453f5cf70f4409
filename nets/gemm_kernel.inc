// The body of nets/gemm_avx512.cc and nets/gemm_avx2.cc: one Eigen GEMM, compiled once per
// instruction set. Each includer renames Eigen's namespace (#define Eigen ...) so that the two
// builds' template instantiations never meet at link time.
#ifndef VILD_GEMM_FN
#error "define VILD_GEMM_FN before including nets/gemm_kernel.inc"
#endif
#define EIGEN_DONT_PARALLELIZE
#include <Eigen/Core>

#include <cstdint>

namespace vild::nets::detail {

namespace {
constexpr std::ptrdiff_t kPinnedL1 = 32 * 1024, kPinnedL2 = 512 * 1024, kPinnedL3 = 16 * 1024 * 1024;
}  // namespace

// C [m, n] (row-major, leading dimension ldc) = or += A B, where A is [m, k] stored row-major
// (ta false) or as its row-major transpose (ta true) with leading dimension lda; B likewise
void VILD_GEMM_FN(int64_t m, int64_t n, int64_t k, const float* a, int64_t lda, bool ta,
                  const float* b, int64_t ldb, bool tb, float* c, int64_t ldc, bool accumulate) {
  // Eigen splits the depth k into blocks sized from the L1 cache it detects, and each block's
  // sum is added to C in turn, so the rounding of a deep product followed the machine: depth
  // 1000 (a TRPO batch) went in blocks of 256 with a 32 KiB L1 and of 336 with 48 KiB on the AVX2
  // kernel. The cache sizes are pinned to a 32 KiB / 512 KiB / 16 MiB machine's, so every CPU
  // of an instruction set gives the same bits (run_loop_compat_test's TRPO fixtures were
  // recorded on a 32 KiB L1).
  static const bool pinned = [] {
    Eigen::setCpuCacheSizes(kPinnedL1, kPinnedL2, kPinnedL3);
    return true;
  }();
  (void)pinned;
  using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using ColMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor>;
  using Stride = Eigen::OuterStride<>;
  Eigen::Map<RowMajor, 0, Stride> cm(c, m, n, Stride(ldc));
  auto run = [&](const auto& am, const auto& bm) {
    if (accumulate) {
      cm.noalias() += am * bm;
    } else {
      cm.noalias() = am * bm;
    }
  };
  auto with_b = [&](const auto& am) {
    if (tb) {
      run(am, Eigen::Map<const ColMajor, 0, Stride>(b, k, n, Stride(ldb)));
    } else {
      run(am, Eigen::Map<const RowMajor, 0, Stride>(b, k, n, Stride(ldb)));
    }
  };
  if (ta) {
    with_b(Eigen::Map<const ColMajor, 0, Stride>(a, m, k, Stride(lda)));
  } else {
    with_b(Eigen::Map<const RowMajor, 0, Stride>(a, m, k, Stride(lda)));
  }
}

}  // namespace vild::nets::detail
