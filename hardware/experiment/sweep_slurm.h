// The Slurm executor of a sweep (sweep.h): the points not yet done are split into
// shards of K points, one shard per task of one job array (a short run must not be a
// task of its own: Slurm's per-task overhead and MaxArraySize, 1001 by default). The
// generated script runs `flexlab sweep-task <dir> --task $SLURM_ARRAY_TASK_ID`, which
// runs its shard's points into <dir>/points (the records the local executor writes).
// The submitter follows the job with squeue until it has left the queue, then builds
// the table from the records (collect_sweep) — the same table as a local run. A shard
// that died leaves its points without records: `--resume` submits those (and the
// failed ones) again. <dir> must be on storage every node sees.
//
// Files: <dir>/slurm/shards.json (the shards' point indices), <dir>/slurm/sweep.sbatch
// (the script), <dir>/slurm/<job>_<task>.out (each task's output).
#pragma once

#include <string>
#include <vector>

#include "hardware/experiment/sweep.h"

namespace flexlab {

struct SlurmSweepOptions {
  std::string flexlab;                 // the absolute path of the flexlab binary the tasks run
  std::size_t points_per_task = 10;    // K; raised so the array stays within max_array_tasks
  std::size_t max_array_tasks = 1000;
  std::string partition;               // "" = the cluster's default
  std::string time_limit = "01:00:00"; // per task (sbatch --time)
  double poll_s = 1.0;                 // squeue period while following
  std::string sbatch = "sbatch", squeue = "squeue";
};

/// Indices split into shards of at most k (k raised to ⌈n / max_tasks⌉ if needed).
std::vector<std::vector<std::size_t>> sweep_shards(const std::vector<std::size_t>& indices, std::size_t k,
                                                   std::size_t max_tasks);

/// The job-array script for `tasks` shards of the sweep in the absolute folder `dir`.
std::string slurm_array_script(const SweepManifest& m, const std::string& dir, const std::string& config_dir,
                               std::size_t tasks, const SlurmSweepOptions& so);

/// Checks and starts the sweep (start_sweep), submits the points not done as a job
/// array, follows it to its end, and collects the table. Throws std::runtime_error if
/// sbatch refuses the job (its message). A result with failed > 0 names no point: the
/// table's error column does ("not run": its shard died).
SweepResult run_sweep_on_slurm(const SweepManifest& m, const SweepOptions& o, const SlurmSweepOptions& so);

/// One array task: runs shard `task` of the started sweep in `dir` (SweepOptions::only)
/// on `jobs` workers.
SweepResult run_sweep_task(const std::string& dir, const std::string& config_dir, std::size_t task, unsigned jobs);

}  // namespace flexlab
