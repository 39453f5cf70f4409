// tools/experiment/reference.h: the authors' own training curves as the reference of a report's
// cells. ../shared/reference_results (its README) holds one gzipped CSV per run of the paper:
// <METHOD>/<env>/<env>-<dataset>-<METHOD>-<hyper-parameters>_s<seed>.csv.gz, with the dataset
// traj_type7_N<pairs>[_SDNTN|_heuristic] and, for VILD, alp2.00 (VILD (IS)) or alp0.00 (w/o IS).
// A run's final score is the paper's: the mean of r_avg (10 greedy test episodes) over its last
// W rows; a cell is the mean and standard error (np.std / sqrt(n)) over the authors' seeds.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace vild::experiment {

/// which of the authors' runs a method of a spec corresponds to: their method folders (the first
/// that has runs of the task is used) and a piece every file name must contain ("" for none)
struct ReferenceKey {
  std::vector<std::string> folders;  // e.g. {"VILD_TRPO", "VILD_TRPO_BCE"}
  std::string must_contain;          // e.g. "_alp2.00_"
};

/// the key of a method from its run's arguments (the subcommand first: "train ... --algo trpo
/// --method vild --is truncated"); false when the authors ran no such method (RL with the env's
/// reward, RIL-Co, UID, BCND)
bool reference_key(const std::vector<std::string>& run_args, ReferenceKey* key);

/// "traj_type7_N<digits>" followed by this suffix names the task's data: "" for normal noise,
/// "_SDNTN", "_heuristic" (the spec's `noise`, case-insensitive); false for any other noise
bool reference_dataset_suffix(const std::string& noise, std::string* suffix);

struct ReferenceRun {
  uint64_t seed = 0;
  std::string file;
  std::vector<double> steps, returns;  // step, r_avg
  double score = 0;                    // mean of r_avg over the last W rows
  std::vector<double> final_cov;       // VILD: cov_k0 ... of the last row (empty otherwise)
};

struct ReferenceCell {
  std::string where;               // the runs as a glob pattern under the reference folder
  std::vector<ReferenceRun> runs;  // by seed
  double mean = 0, se = 0;         // over runs (NaN when there is none)
};

/// the authors' runs of `env` and the task's data for `key` under `dir`, scored with `window`
/// rows; an empty cell when there are none. Throws naming the file if one cannot be read.
ReferenceCell load_reference(const std::string& dir, const std::string& env,
                             const std::string& noise, const ReferenceKey& key, int window);

/// where the authors' curves are by default: $VILD_REFERENCE, else reference_results in the
/// shared data folder (vild/shared_data.h); "" when neither exists
std::string default_reference_dir();

}  // namespace vild::experiment
