// tools/bench/bench_vild.h: timings of VILD's updates (wired to `vild bench vild`), torch-free.
#pragma once

#include <ostream>

#include "tools/bench/bench_report.h"

namespace vild::bench {

/// Times, with 1 and/or 2 threads (options.threads), on synthetic demonstrations of the reference's sizes
/// (10 demonstrators x 1000 rows): one full on-policy update (5 reward updates with q_step 10,
/// then TRPO, 1000 agent rows, HalfCheetah sizes 17/6), the late-phase one (q_step 1), and one
/// off-policy step (a VILD update + a SAC update on the same batch of 256, Humanoid sizes 376/17).
void bench_vild_updates(std::ostream& os, const BenchOptions& options);

}  // namespace vild::bench
