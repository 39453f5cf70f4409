#include "nets/gemm.h"

#include <ATen/Functions.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "vild/error.h"

namespace vild::nets {

namespace detail {
void sgemm_avx512(int64_t m, int64_t n, int64_t k, const float* a, int64_t lda, bool ta,
                  const float* b, int64_t ldb, bool tb, float* c, int64_t ldc, bool accumulate);
void sgemm_avx2(int64_t m, int64_t n, int64_t k, const float* a, int64_t lda, bool ta,
                const float* b, int64_t ldb, bool tb, float* c, int64_t ldc, bool accumulate);
}  // namespace detail

namespace {

using Kernel = void (*)(int64_t, int64_t, int64_t, const float*, int64_t, bool, const float*,
                        int64_t, bool, float*, int64_t, bool);

struct Selected {
  Kernel fn = nullptr;
  const char* name = "aten";
};

const Selected& selected() {
  static const Selected s = [] {
    Selected out;
    __builtin_cpu_init();
    // "aten": torch's at::mm everywhere; "avx2": the AVX2 kernel even on an AVX-512 CPU (the
    // bits the AVX2 machines give, e.g. for tests/tools/run_loop_compat_test.cc's fixtures)
    const char* env = std::getenv("VILD_GEMM");
    if (env != nullptr && std::string(env) == "aten") return out;
    if (env != nullptr && std::string(env) == "avx2" && __builtin_cpu_supports("avx2") &&
        __builtin_cpu_supports("fma")) {
      out.fn = &detail::sgemm_avx2;
      out.name = "avx2";
      return out;
    }
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
        __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512bw") &&
        __builtin_cpu_supports("fma")) {
      out.fn = &detail::sgemm_avx512;
      out.name = "avx512";
    } else if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) {
      out.fn = &detail::sgemm_avx2;
      out.name = "avx2";
    }
    return out;
  }();
  return s;
}

// a 2-D float32 tensor as (pointer, leading dimension, transposed) when one of its dimensions
// has unit stride; false otherwise
struct View {
  const float* p = nullptr;
  int64_t ld = 0;
  bool trans = false;
};

bool view_of(const at::Tensor& t, View& v) {
  if (t.dim() != 2 || t.scalar_type() != at::kFloat || !t.device().is_cpu()) return false;
  const int64_t r = t.size(0), c = t.size(1);
  int64_t s0 = t.stride(0), s1 = t.stride(1);
  if (c == 1) s1 = 1;  // a single column or row: its other stride is never used
  if (r == 1) s0 = std::max<int64_t>(c, 1);
  v.p = t.data_ptr<float>();
  if (s1 == 1 && s0 >= c) {
    v.ld = s0;
    v.trans = false;
    return true;
  }
  if (s0 == 1 && s1 >= r) {
    v.ld = s1;
    v.trans = true;
    return true;
  }
  return false;
}

}  // namespace

std::string gemm_kernel_name() { return selected().name; }

void gemm_out(const at::Tensor& out, const at::Tensor& a, const at::Tensor& b, bool accumulate) {
  VILD_CHECK(a.dim() == 2 && b.dim() == 2 && out.dim() == 2 && a.size(1) == b.size(0) &&
                 out.size(0) == a.size(0) && out.size(1) == b.size(1),
             "nets::gemm_out: shapes ", a.sizes(), " x ", b.sizes(), " -> ", out.sizes(),
             " do not multiply");
  const int64_t m = a.size(0), k = a.size(1), n = b.size(1);
  const Selected& s = selected();
  View va, vb, vc;
  if (s.fn == nullptr || m == 0 || n == 0 || !view_of(a, va) || !view_of(b, vb) ||
      !view_of(out, vc) || vc.trans) {
    if (accumulate) {
      out.addmm_(a, b);
    } else {
      at::Tensor o = out;
      at::mm_out(o, a, b);
    }
    return;
  }
  gemm_raw(m, n, k, va.p, va.ld, va.trans, vb.p, vb.ld, vb.trans, out.data_ptr<float>(), vc.ld,
           accumulate);
}

void gemm_raw(int64_t m, int64_t n, int64_t k, const float* a, int64_t lda, bool ta, const float* b,
              int64_t ldb, bool tb, float* c, int64_t ldc, bool accumulate) {
  if (m == 0 || n == 0) return;
  if (k == 0) {
    if (!accumulate)
      for (int64_t i = 0; i < m; ++i) std::fill(c + i * ldc, c + i * ldc + n, 0.0f);
    return;
  }
  const Selected& s = selected();
  if (s.fn != nullptr) {
    s.fn(m, n, k, a, lda, ta, b, ldb, tb, c, ldc, accumulate);
    return;
  }
  // torch's at::mm on views of the buffers
  const auto view = [](const float* p, int64_t rows, int64_t cols, int64_t ld, bool trans) {
    at::Tensor t = at::from_blob(const_cast<float*>(p), {trans ? cols : rows, trans ? rows : cols},
                                 {ld, 1}, at::kFloat);
    return trans ? t.t() : t;
  };
  at::Tensor out = at::from_blob(c, {m, n}, {ldc, 1}, at::kFloat);
  if (accumulate) {
    out.addmm_(view(a, m, k, lda, ta), view(b, k, n, ldb, tb));
  } else {
    at::mm_out(out, view(a, m, k, lda, ta), view(b, k, n, ldb, tb));
  }
}

at::Tensor mm(const at::Tensor& a, const at::Tensor& b) {
  at::Tensor out = at::empty({a.size(0), b.size(1)}, a.options());
  gemm_out(out, a, b);
  return out;
}

at::Tensor addmm(const at::Tensor& bias, const at::Tensor& a, const at::Tensor& b) {
  // a fresh tensor: expand(...).contiguous() would return bias itself for one row
  at::Tensor out = at::empty({a.size(0), b.size(1)}, a.options());
  out.copy_(bias.expand({a.size(0), b.size(1)}));
  gemm_out(out, a, b, /*accumulate=*/true);
  return out;
}

}  // namespace vild::nets
