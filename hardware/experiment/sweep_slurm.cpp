#include "hardware/experiment/sweep_slurm.h"

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <thread>

#include "model/json_fields.h"

namespace flexlab {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// The output of a command (its exit status in *status), or throws if it cannot start.
std::string run_command(const std::string& cmd, int* status) {
  FILE* f = popen((cmd + " 2>&1").c_str(), "r");
  if (!f) throw std::runtime_error("cannot run: " + cmd);
  std::string out;
  std::array<char, 4096> buf;
  for (std::size_t n; (n = std::fread(buf.data(), 1, buf.size(), f)) > 0;) out.append(buf.data(), n);
  const int st = pclose(f);
  if (status) *status = st;
  return out;
}

// A path as one shell word; Slurm's #SBATCH lines take no quoting, so a folder with
// blanks or quotes is refused rather than half-quoted.
std::string shell_word(const std::string& s, const std::string& what) {
  if (s.empty() || s.find_first_of(" \t\n'\"\\$`") != std::string::npos) {
    throw std::invalid_argument(what + ": \"" + s + "\" must have no blanks, quotes, '\\', '$' or '`' (it goes into a Slurm script)");
  }
  return s;
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  return s;
}

}  // namespace

std::vector<std::vector<std::size_t>> sweep_shards(const std::vector<std::size_t>& indices, std::size_t k,
                                                   std::size_t max_tasks) {
  k = std::max<std::size_t>(k, 1);
  if (max_tasks > 0) k = std::max(k, (indices.size() + max_tasks - 1) / max_tasks);
  std::vector<std::vector<std::size_t>> out;
  for (std::size_t i = 0; i < indices.size(); i += k) {
    out.emplace_back(indices.begin() + static_cast<std::ptrdiff_t>(i),
                     indices.begin() + static_cast<std::ptrdiff_t>(std::min(indices.size(), i + k)));
  }
  return out;
}

std::string slurm_array_script(const SweepManifest& m, const std::string& dir, const std::string& config_dir,
                               std::size_t tasks, const SlurmSweepOptions& so) {
  const std::string d = shell_word(dir, "--out"), c = shell_word(config_dir, "--config-dir"),
                    exe = shell_word(so.flexlab, "flexlab");
  std::string s = "#!/bin/sh\n";
  s += "# flexlab sweep " + m.name + ": " + std::to_string(tasks) + " tasks (hardware/experiment/sweep_slurm.h)\n";
  s += "#SBATCH --job-name=flexlab-" + m.name + "\n";
  s += "#SBATCH --array=0-" + std::to_string(tasks - 1) + "\n";
  s += "#SBATCH --output=" + d + "/slurm/%A_%a.out\n";
  s += "#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n";
  s += "#SBATCH --time=" + shell_word(so.time_limit, "--time") + "\n";
  if (!so.partition.empty()) s += "#SBATCH --partition=" + shell_word(so.partition, "--partition") + "\n";
  s += "exec " + exe + " sweep-task " + d + " --task \"$SLURM_ARRAY_TASK_ID\" --config-dir " + c + "\n";
  return s;
}

SweepResult run_sweep_on_slurm(const SweepManifest& m, const SweepOptions& o, const SlurmSweepOptions& so) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string dir = fs::absolute(o.out_dir).lexically_normal().string();
  const std::string config = fs::absolute(o.config_dir).lexically_normal().string();
  shell_word(dir, "--out");
  start_sweep(m, dir, config, o.resume);
  const std::vector<SweepPoint> points = sweep_points(m);
  std::vector<std::size_t> pending;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!sweep_point_done(dir, points[i])) pending.push_back(i);
  }
  std::size_t submitted = 0;
  if (!pending.empty()) {
    const auto shards = sweep_shards(pending, so.points_per_task, so.max_array_tasks);
    fs::create_directories(fs::path(dir) / "slurm");
    std::ofstream(fs::path(dir) / "slurm" / "shards.json") << json{{"shards", shards}}.dump() << "\n";
    const fs::path script = fs::path(dir) / "slurm" / "sweep.sbatch";
    std::ofstream(script) << slurm_array_script(m, dir, config, shards.size(), so);
    int st = 0;
    const std::string out = trim(run_command(so.sbatch + " --parsable " + script.string(), &st));
    const std::string job = out.substr(0, out.find(';'));
    if (st != 0 || job.empty() || job.find_first_not_of("0123456789") != std::string::npos) {
      throw std::runtime_error("sbatch refused the sweep's job array: " + out);
    }
    submitted = pending.size();
    for (std::size_t last_done = ~std::size_t{0};;) {
      const std::string q = trim(run_command(so.squeue + " -h -j " + job + " -o %i", &st));
      std::size_t done = 0;
      for (const std::size_t i : pending) done += sweep_point_done(dir, points[i]);
      if (o.progress && done != last_done) {
        SweepProgress p;
        p.done = done;
        p.total = pending.size();
        p.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        o.progress(p);
        last_done = done;
      }
      // Gone from the queue (squeue answers nothing, or "Invalid job id" once purged).
      if (q.empty() || q.find("Invalid job id") != std::string::npos) break;
      if (st != 0) throw std::runtime_error("squeue failed: " + q);
      std::this_thread::sleep_for(std::chrono::duration<double>(so.poll_s));
    }
  }
  SweepResult r = collect_sweep(m, dir);
  r.ran = submitted;
  r.skipped = points.size() - submitted;
  r.workers = 0;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

SweepResult run_sweep_task(const std::string& dir, const std::string& config_dir, std::size_t task, unsigned jobs) {
  const SweepManifest m = sweep_from_json(json_load_file((fs::path(dir) / "manifest.json").string()), config_dir);
  const json shards = json_load_file((fs::path(dir) / "slurm" / "shards.json").string());
  if (!shards.contains("shards") || !shards["shards"].is_array() || task >= shards["shards"].size()) {
    throw std::invalid_argument("--task: " + std::to_string(task) + " is not a shard of " + dir);
  }
  SweepOptions o;
  o.out_dir = dir;
  o.config_dir = config_dir;
  o.jobs = jobs;
  o.resume = true;  // a task run again keeps what it did
  o.only = shards["shards"][task].get<std::vector<std::size_t>>();
  return run_sweep(m, o);
}

}  // namespace flexlab
