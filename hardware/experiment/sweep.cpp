#include "hardware/experiment/sweep.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <random>
#include <set>
#include <stdexcept>
#include <thread>

#include "hardware/experiment/experiment.h"
#include "model/config_files.h"
#include "model/json_fields.h"

namespace flexlab {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

const std::string P = "sweep";

std::vector<json> axis_values(const json& a, const std::string& p) {
  const int given = a.contains("values") + a.contains("range") + a.contains("random");
  if (given != 1) json_error(p, "give exactly one of \"values\", \"range\", \"random\"");
  std::vector<json> out;
  if (a.contains("values")) {
    const json& v = a["values"];
    if (!v.is_array() || v.empty() || v.size() > kMaxSweepPoints) {
      json_error(p + ".values", "expected a list of 1 … " + std::to_string(kMaxSweepPoints) + " values");
    }
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (v[i].is_number()) json_check_finite(v[i].get<double>(), p + ".values[" + std::to_string(i) + "]");
      out.push_back(v[i]);
    }
    return out;
  }
  if (a.contains("range")) {
    const json& r = a["range"];
    const std::string rp = p + ".range";
    json_check_keys(r, rp, {"from", "to", "count"});
    const double from = json_number(r, "from", rp, NAN), to = json_number(r, "to", rp, NAN);
    const long n = json_integer(r, "count", rp, -1, 2, static_cast<long>(kMaxSweepPoints));
    for (long i = 0; i < n; ++i) out.push_back(i == n - 1 ? to : from + (to - from) * static_cast<double>(i) / static_cast<double>(n - 1));
    return out;
  }
  const json& r = a["random"];
  const std::string rp = p + ".random";
  json_check_keys(r, rp, {"count", "seed", "uniform", "integer"});
  const long n = json_integer(r, "count", rp, -1, 1, static_cast<long>(kMaxSweepPoints));
  const long seed = json_integer(r, "seed", rp, -1, 0, 9007199254740991L);
  if (r.contains("uniform") == r.contains("integer")) json_error(rp, "give exactly one of \"uniform\": [lo, hi], \"integer\": [lo, hi]");
  const bool integer = r.contains("integer");
  const std::string bp = rp + (integer ? ".integer" : ".uniform");
  const json& b = r[integer ? "integer" : "uniform"];
  if (!b.is_array() || b.size() != 2 || !b[0].is_number() || !b[1].is_number()) json_error(bp, "expected [lo, hi]");
  const double lo = b[0].get<double>(), hi = b[1].get<double>();
  json_check_finite(lo, bp + "[0]");
  json_check_finite(hi, bp + "[1]");
  if (!(lo < hi)) json_error(bp, "expected lo < hi");
  if (integer && (lo != std::floor(lo) || hi != std::floor(hi) || std::abs(lo) > 9e15 || std::abs(hi) > 9e15)) {
    json_error(bp, "expected two integers");
  }
  std::mt19937_64 rng(static_cast<std::uint64_t>(seed));
  for (long i = 0; i < n; ++i) {
    const std::uint64_t x = rng();
    if (integer) {
      const auto span = static_cast<std::uint64_t>(hi - lo) + 1;
      out.push_back(static_cast<long long>(lo) + static_cast<long long>(x % span));
    } else {
      const double u = static_cast<double>(x >> 11) * 0x1.0p-53;  // [0, 1), 53 bits
      out.push_back(lo + (hi - lo) * u);
    }
  }
  return out;
}

std::string csv_cell(const json& v) {
  if (v.is_null()) return "";
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  if (v.is_number()) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", v.get<double>());
    return buf;
  }
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  std::string s = v.is_string() ? v.get<std::string>() : v.dump();
  for (char& c : s) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  if (s.find_first_of(",\"") == std::string::npos) return s;
  std::string q = "\"";
  for (const char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

void write_atomically(const fs::path& file, const std::string& text) {
  const fs::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
    out << text;
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, file);
}

}  // namespace

SweepManifest sweep_from_json(const json& c, const std::string& config_dir) {
  json_check_keys(c, P, {"name", "title", "description", "notes", "base", "patch", "run", "axes", "collect"});
  SweepManifest m;
  m.source = c;
  m.name = json_string(c, "name", P);
  if (!file_name_safe(m.name)) json_error(P + ".name", "expected 1 … 64 letters, digits, '_', '-', '+' or '.'");
  m.title = json_string(c, "title", P, "");
  const std::string base = json_string(c, "base", P);
  m.base = load_config(config_reference(config_dir, "experiments", base, P + ".base"), base, P + ".base");
  if (c.contains("patch")) {
    if (!c["patch"].is_object()) json_error(P + ".patch", "expected an object (a JSON merge patch on the base)");
    m.base.merge_patch(c["patch"]);
  }
  m.run = json_string(c, "run", P, "");
  const json& axes = json_require(c, "axes", P);
  if (!axes.is_array() || axes.empty() || axes.size() > kMaxSweepAxes) {
    json_error(P + ".axes", "expected 1 … " + std::to_string(kMaxSweepAxes) + " axes");
  }
  std::set<std::string> names;
  double total = 1;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    const std::string ap = P + ".axes[" + std::to_string(i) + "]";
    json_check_keys(axes[i], ap, {"name", "pointer", "values", "range", "random", "description"});
    SweepAxis a;
    a.name = json_string(axes[i], "name", ap);
    if (!file_name_safe(a.name) || a.name == "id" || a.name == "error") {
      json_error(ap + ".name", "expected a column name of 1 … 64 letters, digits, '_', '-', '+' or '.' (not id, error)");
    }
    if (!names.insert(a.name).second) json_error(ap + ".name", "\"" + a.name + "\" is another axis's name");
    a.pointer = json_string(axes[i], "pointer", ap);
    try {
      const json::json_pointer ptr(a.pointer);
      if (ptr.empty()) json_error(ap + ".pointer", "must name a field of the experiment, not the whole of it");
      if (!m.base.contains(ptr.parent_pointer())) {
        json_error(ap + ".pointer", "\"" + ptr.parent_pointer().to_string() + "\" is not in the base experiment");
      }
    } catch (const json::exception& e) {
      json_error(ap + ".pointer", std::string("not a JSON pointer: ") + e.what());
    }
    a.values = axis_values(axes[i], ap);
    total *= static_cast<double>(a.values.size());
    m.axes.push_back(std::move(a));
  }
  if (total > static_cast<double>(kMaxSweepPoints)) {
    json_error(P + ".axes", "the axes make " + json_number_text(total) + " points, more than " +
                                std::to_string(kMaxSweepPoints));
  }
  const json& collect = json_require(c, "collect", P);
  if (!collect.is_array() || collect.empty() || collect.size() > kMaxSweepFigures) {
    json_error(P + ".collect", "expected 1 … " + std::to_string(kMaxSweepFigures) + " figures");
  }
  for (std::size_t i = 0; i < collect.size(); ++i) {
    const std::string fp = P + ".collect[" + std::to_string(i) + "]";
    if (!collect[i].is_string()) json_error(fp, "expected \"<report>.<field>\", e.g. \"step.overshoot_percent\"");
    const std::string f = collect[i].get<std::string>();
    if (f.size() > 200 || f.find('.') == std::string::npos || f.front() == '.' || f.back() == '.' ||
        f.find("..") != std::string::npos || f.find(',') != std::string::npos || f.find('"') != std::string::npos) {
      json_error(fp, "expected \"<report>.<field>[.<field>…]\", e.g. \"step.overshoot_percent\"");
    }
    if (names.count(f)) json_error(fp, "\"" + f + "\" is also an axis's name");
    m.collect.push_back(f);
  }
  return m;
}

std::vector<SweepPoint> sweep_points(const SweepManifest& m) {
  std::size_t total = 1;
  for (const SweepAxis& a : m.axes) total *= a.values.size();
  const int width = std::max<int>(4, static_cast<int>(std::to_string(total - 1).size()));
  std::vector<SweepPoint> out;
  out.reserve(total);
  for (std::size_t i = 0; i < total; ++i) {
    SweepPoint p;
    std::string id = std::to_string(i);
    p.id = "p" + std::string(static_cast<std::size_t>(std::max<int>(0, width - static_cast<int>(id.size()))), '0') + id;
    p.values.resize(m.axes.size());
    std::size_t rest = i;
    for (std::size_t k = m.axes.size(); k-- > 0;) {  // the last axis varies fastest
      p.values[k] = m.axes[k].values[rest % m.axes[k].values.size()];
      rest /= m.axes[k].values.size();
    }
    p.experiment = m.base;
    for (std::size_t k = 0; k < m.axes.size(); ++k) {
      const json::json_pointer ptr(m.axes[k].pointer);
      if (!p.experiment.contains(ptr.parent_pointer()) || !p.experiment[ptr.parent_pointer()].is_structured()) {
        json_error(P + ".axes[" + std::to_string(k) + "].pointer",
                   "\"" + ptr.parent_pointer().to_string() + "\" is not an object or list of the base experiment");
      }
      p.experiment[ptr] = p.values[k];
    }
    out.push_back(std::move(p));
  }
  return out;
}

std::vector<json> sweep_figures(const SweepManifest& m, const json& summary) {
  std::string run = m.run;
  const json* runs = json_member(summary, "runs");
  if (run.empty() && runs && runs->is_array() && !runs->empty()) run = (*runs)[0].value("run", "");
  std::vector<json> out;
  for (const std::string& f : m.collect) {
    std::vector<std::string> parts;
    for (std::size_t a = 0, b; a <= f.size(); a = b + 1) {
      b = f.find('.', a);
      if (b == std::string::npos) b = f.size();
      parts.push_back(f.substr(a, b - a));
    }
    const json* at = nullptr;
    if (parts[0] == "runs" && runs && runs->is_array()) {
      for (const json& r : *runs) {
        if (r.value("run", "") == run) at = &r;
      }
    } else if (const json* rep = json_member(summary, parts[0].c_str()); rep && rep->is_object()) {
      at = json_member(*rep, run.c_str());
    }
    for (std::size_t k = 1; at && k < parts.size(); ++k) at = at->is_object() ? json_member(*at, parts[k].c_str()) : nullptr;
    out.push_back(at && (at->is_primitive()) ? *at : json());
  }
  return out;
}

json sweep_table_json(const std::string& csv) {
  json columns = json::array(), rows = json::array();
  std::size_t at = 0;
  while (at < csv.size()) {
    std::size_t end = csv.find('\n', at);
    if (end == std::string::npos) end = csv.size();
    json cells = json::array();
    for (std::size_t i = at; i <= end;) {
      std::string v;
      bool quoted = false;
      if (i < end && csv[i] == '"') {  // "…" with "" for a quote (csv_cell)
        quoted = true;
        for (++i; i < end; ++i) {
          if (csv[i] == '"' && i + 1 < end && csv[i + 1] == '"') {
            v += '"';
            ++i;
          } else if (csv[i] == '"') {
            ++i;
            break;
          } else {
            v += csv[i];
          }
        }
      } else {
        const std::size_t comma = std::min(csv.find(',', i), end);
        v = csv.substr(i, comma - i);
        i = comma;
      }
      ++i;  // past the comma (or the line's end)
      if (at == 0) {  // the header: names
        cells.push_back(v);
        continue;
      }
      char* stop = nullptr;
      const double d = v.empty() ? 0.0 : std::strtod(v.c_str(), &stop);
      if (v.empty()) {
        cells.push_back(nullptr);
      } else if (!quoted && stop && *stop == '\0' && std::isfinite(d)) {
        cells.push_back(d);
      } else {
        cells.push_back(v);
      }
    }
    if (at == 0) {
      columns = std::move(cells);
    } else if (!(cells.size() == 1 && cells[0].is_null())) {
      rows.push_back(std::move(cells));
    }
    at = end + 1;
  }
  return {{"columns", columns}, {"rows", rows}};
}

std::string sweep_csv_header(const SweepManifest& m) {
  std::string h = "id";
  for (const SweepAxis& a : m.axes) h += "," + a.name;
  for (const std::string& f : m.collect) h += "," + f;
  return h + ",error\n";
}

std::string sweep_csv_row(const SweepManifest& m, const SweepPoint& p, const std::vector<json>& figures,
                          const std::string& error) {
  std::string r = p.id;
  for (const json& v : p.values) r += "," + csv_cell(v);
  for (std::size_t k = 0; k < m.collect.size(); ++k) r += "," + csv_cell(k < figures.size() ? figures[k] : json());
  return r + "," + csv_cell(error) + "\n";
}

void start_sweep(const SweepManifest& m, const std::string& out_dir, const std::string& config_dir, bool resume) {
  const std::vector<SweepPoint> points = sweep_points(m);
  const fs::path out = out_dir, manifest = out / "manifest.json";
  fs::create_directories(out / "points");
  if (fs::exists(manifest)) {
    const json old = json_load_file(manifest.string());
    if (!resume) throw std::invalid_argument("--out: " + out.string() + " holds a sweep already (--resume to go on with it)");
    if (old != m.source) throw std::invalid_argument("--resume: " + manifest.string() + " is another manifest's sweep");
  }
  // The first and the last point (every axis at its first, then its last value) are
  // prepared fully before anything runs: a bad field or value fails here, by name.
  for (const SweepPoint* p : {&points.front(), &points.back()}) {
    RunOptions ro;
    ro.first_run_only = true;
    try {
      prepare_experiment(p->experiment, config_dir, ro);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string(e.what()) + " (sweep point " + p->id + ")");
    }
  }
  write_atomically(manifest, m.source.dump(2) + "\n");
}

namespace {

// A point's record, if it was done without error (its figures), else nullopt.
std::optional<std::vector<json>> done_record(const fs::path& file, const SweepPoint& p) {
  if (!fs::exists(file)) return std::nullopt;
  try {
    const json done = json_load_file(file.string());
    if (done.value("values", json()) == json(p.values) && done.value("error", "x").empty()) {
      return done.at("figures").get<std::vector<json>>();
    }
  } catch (const std::exception&) {
  }
  return std::nullopt;  // missing, failed or damaged (a killed writer): run it again
}

}  // namespace

bool sweep_point_done(const std::string& out_dir, const SweepPoint& p) {
  return done_record(fs::path(out_dir) / "points" / (p.id + ".json"), p).has_value();
}

std::string sweep_table_from_records(const SweepManifest& m, const std::string& out_dir, std::size_t* failed,
                                     double* points_s) {
  std::string table = sweep_csv_header(m);
  for (const SweepPoint& p : sweep_points(m)) {
    const fs::path file = fs::path(out_dir) / "points" / (p.id + ".json");
    std::vector<json> figures(m.collect.size());
    std::string error = "not run";
    try {
      if (fs::exists(file)) {
        const json rec = json_load_file(file.string());
        figures = rec.at("figures").get<std::vector<json>>();
        error = rec.value("error", "no error field");
        if (points_s) *points_s += rec.value("wall_s", 0.0);
      }
    } catch (const std::exception& e) {
      error = std::string("damaged record: ") + e.what();
    }
    if (failed) *failed += !error.empty();
    table += sweep_csv_row(m, p, figures, error);
  }
  return table;
}

SweepResult collect_sweep(const SweepManifest& m, const std::string& out_dir) {
  SweepResult res;
  std::size_t points = 1;
  for (const SweepAxis& a : m.axes) points *= a.values.size();
  res.points = points;
  const std::string table = sweep_table_from_records(m, out_dir, &res.failed, &res.points_s);
  res.table = (fs::path(out_dir) / (m.name + ".csv")).string();
  write_atomically(res.table, table);
  return res;
}

SweepResult run_sweep(const SweepManifest& m, const SweepOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<SweepPoint> points = sweep_points(m);
  const fs::path out = o.out_dir, pdir = out / "points";
  if (o.only.empty()) {
    start_sweep(m, o.out_dir, o.config_dir, o.resume);
  } else if (!fs::exists(out / "manifest.json") || json_load_file((out / "manifest.json").string()) != m.source) {
    throw std::invalid_argument("--out: " + out.string() + " does not hold this sweep (a share runs in a started sweep)");
  }
  std::vector<std::size_t> todo = o.only;
  if (todo.empty()) {
    for (std::size_t i = 0; i < points.size(); ++i) todo.push_back(i);
  }
  for (const std::size_t i : todo) {
    if (i >= points.size()) throw std::invalid_argument("only: point " + std::to_string(i) + " is not in the sweep");
  }

  std::vector<std::string> rows(points.size());
  std::vector<bool> failed(points.size(), false), skipped(points.size(), false);
  std::atomic<std::size_t> next{0};
  std::mutex mu;
  SweepProgress progress;
  double points_s = 0;  // Σ the points' own run_experiment times
  progress.total = todo.size();
  const auto work = [&] {
    for (std::size_t t; (t = next.fetch_add(1)) < todo.size();) {
      if (o.stop && o.stop()) break;
      const std::size_t i = todo[t];
      const SweepPoint& p = points[i];
      const fs::path file = pdir / (p.id + ".json");
      std::vector<json> figures;
      std::string error;
      bool reused = false;
      if (o.resume) {
        if (auto f = done_record(file, p)) {
          figures = std::move(*f);
          reused = true;
        }
      }
      double point_s = 0;
      if (!reused) {
        json summary;
        const auto p0 = std::chrono::steady_clock::now();
        try {
          const ExperimentResult r = run_experiment(p.experiment, o.config_dir);
          summary = r.summary;
          figures = sweep_figures(m, summary);
          if (!r.ok()) error = "a run failed (see points/" + p.id + ".json)";
        } catch (const std::exception& e) {
          error = e.what();
          figures.assign(m.collect.size(), json());
        }
        point_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - p0).count();
        json rec = {{"id", p.id},         {"values", p.values}, {"figures", figures},
                    {"error", error},     {"wall_s", point_s},  {"summary", summary}};
        write_atomically(file, rec.dump() + "\n");
      }
      std::lock_guard<std::mutex> lock(mu);
      points_s += point_s;
      rows[i] = sweep_csv_row(m, p, figures, error);
      failed[i] = !error.empty();
      skipped[i] = reused;
      ++progress.done;
      progress.skipped += reused;
      progress.failed += !error.empty();
      progress.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (o.progress) o.progress(progress);
    }
  };
  unsigned jobs = o.jobs ? o.jobs : std::max(1u, std::thread::hardware_concurrency());
  jobs = static_cast<unsigned>(std::min<std::size_t>(jobs, todo.size()));
  std::vector<std::thread> pool;
  for (unsigned k = 1; k < jobs; ++k) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();

  for (const std::size_t i : todo) {
    if (rows[i].empty()) {
      rows[i] = sweep_csv_row(m, points[i], std::vector<json>(m.collect.size()), "not run");
      failed[i] = true;
    }
  }
  SweepResult res;
  if (o.only.empty()) {
    std::string table = sweep_csv_header(m);
    for (const std::string& r : rows) table += r;
    res.table = (out / (m.name + ".csv")).string();
    write_atomically(res.table, table);
  }
  res.points = todo.size();
  for (const std::size_t i : todo) {
    res.skipped += skipped[i];
    res.failed += failed[i];
  }
  res.ran = res.points - res.skipped;
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  res.points_s = points_s;
  res.workers = jobs;
  return res;
}

}  // namespace flexlab
