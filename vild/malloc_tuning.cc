#include "vild/malloc_tuning.h"

#include <cstddef>  // defines __GLIBC__ on glibc systems

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace vild {

bool tune_malloc_for_tensors() {
#if defined(__GLIBC__)
  constexpr int kMmapThreshold = 32 << 20;  // bytes (glibc caps it at 32 MB on 64-bit)
  constexpr int kTrimThreshold = 1 << 30;
  constexpr int kTopPad = 64 << 20;
  bool ok = mallopt(M_MMAP_THRESHOLD, kMmapThreshold) == 1;
  ok = mallopt(M_TRIM_THRESHOLD, kTrimThreshold) == 1 && ok;
  ok = mallopt(M_TOP_PAD, kTopPad) == 1 && ok;
  return ok;
#else
  return false;
#endif
}

}  // namespace vild
