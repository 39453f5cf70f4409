// tools/bench/bench_report.h: the figures of `vild bench vild|rl` with 1 and 2 threads, side by
// side with the authors' code (the JSON of ../shared/bench/peer/peer_bench.py), as a table or as
// JSON (torch-free header).
#pragma once

#include <cmath>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

namespace vild::bench {

struct BenchOptions {
  std::string peer_file;            // --peer: peer_bench.py's JSON ("" = none)
  bool json = false;                // --json: one JSON object on stdout instead of the table
  bool breakdown = false;           // --breakdown: the parts of each update (vild bench vild)
  std::vector<int> threads = {1, 2};  // --threads: the thread settings to time
};

/// one figure: `key` is the peer harness's benchmark name where it has one (the ratio is taken
/// against it), else a name of ours; ms per call with 1 and 2 threads (NaN = not timed)
struct Figure {
  std::string key, what;
  double ms_1 = NAN, ms_2 = NAN;
  bool part = false;  // a part of the figure above it (--breakdown): printed indented, no peer
};

class BenchReport {
 public:
  /// throws vild::Error when options.threads holds a setting other than 1 and 2
  BenchReport(std::string title, BenchOptions options);
  /// reads the peer JSON (throws vild::Error naming the file and what is wrong with it)
  void load_peer();
  void add(Figure f) { figures_.push_back(std::move(f)); }
  /// the figure `key` at `threads` (1 or 2): added in the order first seen, filled for each
  /// thread setting
  void set(const std::string& key, const std::string& what, int threads, double ms,
           bool part = false);
  /// an update's "time/<phase>_ms" metrics (but time/update_ms) as parts "<key>.<phase>"
  void set_phases(const std::string& key, const std::string& label, int threads,
                  const std::vector<std::pair<std::string, double>>& metrics);
  void note(std::string line) { notes_.push_back(std::move(line)); }
  /// the table (figures, the peer's figure and ratio peer / ours for each thread setting)
  void print(std::ostream& os) const;
  /// {"cpu", "threads", "figures": {key: {what, ms_1_thread, ms_2_threads, peer_ms_1_thread,
  /// peer_ms_2_threads, ratio_1_thread, ratio_2_threads}}, "notes"}
  std::string json() const;
  const BenchOptions& options() const { return options_; }

 private:
  double peer_ms(const std::string& key, int threads) const;  // NaN if absent
  std::string title_;
  BenchOptions options_;
  std::vector<Figure> figures_;
  std::vector<std::string> notes_;
  std::vector<std::pair<std::string, double>> peer_1_, peer_2_;  // key, ms
  std::string peer_machine_;
};

/// "AMD EPYC 7B13 (2 CPUs, avx512f)" from /proc/cpuinfo ("unknown CPU" where it is absent)
std::string cpu_description();

}  // namespace vild::bench
