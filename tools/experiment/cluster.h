// tools/experiment/cluster.h: handing a spec's runs to a cluster's engine instead of the local
// runner, and planning them.
//
// * `vild experiment run-one SPEC --out DIR --index I`: runs the I-th run of the spec (the index
//   `--dry-run` prints; the order of expand_runs, independent of --only) with the local runner's
//   rules: finished (summary.json) is skipped, interrupted (checkpoint) resumed, else started afresh.
//   Locks: a shared flock on DIR/runner.lock (no local runner at the same time) and an exclusive one
//   on DIR/locks/<I>.lock (one process per run). Every attempt is recorded in <run>/attempt.json
//   (host, pid, SLURM job/array ids, status running|done|failed, exit code), which `status` reads.
// * SLURM (`run --backend slurm`): DIR/slurm/<spec>.sbatch, a job array whose task i is
//   `run-one --index i`, submitted with `sbatch --array=<indices>%M`; the job ids are appended to
//   DIR/slurm/jobs.json.
// * MPI (`mpirun -n R vild experiment run ... --backend mpi`): no MPI library; the rank and size come
//   from OpenMPI's OMPI_COMM_WORLD_RANK/SIZE (or PMIX_RANK / PMI_RANK, PMI_SIZE). Rank 0 writes the
//   schedule (longest expected first onto the least loaded rank) to DIR/mpi/schedule.json; each rank
//   runs its share one after another through the run-one path.
// * `status DIR`: done / running / queued / failed per run from the run directories, attempt.json,
//   the local runner's state.json, and squeue / sacct when they answer.
// Planning (`plan SPEC`, the MPI backend's schedule) is tools/experiment/plan.h.
#pragma once

#include <set>
#include <string>
#include <vector>

#include "tools/experiment/plan.h"
#include "tools/experiment/runner.h"
#include "tools/experiment/spec.h"

namespace vild::experiment {

struct RunOneOptions {
  std::string out_dir;
  std::string vild_path;    // empty: this executable
  int index = -1;
  int threads_per_run = 1;  // env threads; 1 = the spec's --threads as written
};

/// 0: the run is finished (now or before); 75: another process holds the run's lock; else the
/// run's exit code (128 + signal when it was killed)
int run_one(const ExperimentSpec& spec, const std::string& spec_path, const RunOneOptions& o);

struct SlurmOptions {
  std::string partition;
  std::string time_limit;               // sbatch --time (e.g. 04:00:00)
  int cpus_per_run = 1;                 // --cpus-per-task; 2+ also sets the runs' --threads
  int max_parallel = 0;                 // the array's %M (0: no limit)
  std::vector<std::string> sbatch_args; // passed to sbatch as they are
  std::string data_dir;                 // --data for the array tasks (absolute)
  std::string spec_path;                // the spec file the array tasks read (absolute)
};

/// writes the job-array script and submits it; 0 on success (or when nothing is left to run)
int submit_slurm(const ExperimentSpec& spec, const RunnerOptions& ro, const SlurmOptions& so);

/// runs this rank's share of the schedule (see above); 0 when all its runs finished
int run_mpi(const ExperimentSpec& spec, const std::string& spec_path, const RunnerOptions& ro);

/// the runs of DIR that were attempted and neither finished nor are running or queued (what
/// `--only failed` selects): failed or killed runs, stopped SLURM tasks, failed local runs
std::set<std::string> failed_run_ids(const ExperimentSpec& spec, const std::string& out_dir);

/// prints done / running / queued / failed for every run of DIR, the failed ones with their log's tail
int print_status(const std::string& out_dir, const std::string& data_dir);

}  // namespace vild::experiment
