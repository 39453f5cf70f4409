// nets/gemm_kernel.inc for AVX-512 (this file is compiled with -mavx512f -mavx512dq -mavx512vl
// -mavx512bw -mavx2 -mfma, see nets/CMakeLists.txt; nets/gemm.cc calls it only on such CPUs)
#define Eigen VildEigenAvx512
#define VILD_GEMM_FN sgemm_avx512
#include "nets/gemm_kernel.inc"
