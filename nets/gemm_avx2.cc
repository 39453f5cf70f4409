// nets/gemm_kernel.inc for AVX2 + FMA (compiled with -mavx2 -mfma, see nets/CMakeLists.txt;
// nets/gemm.cc calls it only on such CPUs)
#define Eigen VildEigenAvx2
#define VILD_GEMM_FN sgemm_avx2
#include "nets/gemm_kernel.inc"
