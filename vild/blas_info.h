// vild/blas_info.h: which BLAS kernels this process runs (torch-free).
//
// libtorch's matrix products in the autograd graphs (VILD's q_psi, omega and reward steps, the
// nets' forward passes) go to the system BLAS, Debian's OpenBLAS 0.3.21, which picks its kernels
// for the CPU when it loads, unless $OPENBLAS_CORETYPE names them. The choice moves wall times by
// up to 1.8x per matrix product on one CPU (docs/vild.md, "The BLAS kernels"), so benchmarks,
// `vild --version` and every run's summary.json name it.
#pragma once

#include <string>

namespace vild {

/// The name of the OpenBLAS core in use ("Haswell", "SkylakeX", "Cooperlake", ...), or "" when
/// the BLAS linked in is not OpenBLAS (asked through openblas_get_corename, looked up at run time).
std::string openblas_core_name();

/// OpenBLAS's version ("OpenBLAS 0.3.21", from openblas_get_config), or "".
std::string openblas_version();

/// One line for reports: "OpenBLAS 0.3.21, core Cooperlake (its own choice)", or with
/// "(OPENBLAS_CORETYPE=Haswell)" when the environment chose; "not OpenBLAS" for another BLAS.
std::string blas_description();

}  // namespace vild
