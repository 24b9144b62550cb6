#include "hardware/recorder.h"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <ostream>
#include <stdexcept>

namespace flexlab {

namespace {

// Reserve at most this many values up front (128 MiB); longer runs grow.
constexpr long kMaxReservedValues = 1L << 24;

// A CSV field: quoted when it contains a separator, a quote or a line break.
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

}  // namespace

Recorder::Recorder(const RecorderLayout& layout, long expected_samples) : layout_(layout) {
  add_group("", {"t"});
  add_group("true.", layout_.true_state);
  add_group("y.", layout_.measurements);
  add_indexed("ref.", layout_.reference_size);
  add_indexed("cmd.", layout_.num_actuators);
  add_indexed("dist.", layout_.num_actuators);
  add_indexed("tau.", layout_.num_actuators);
  if (layout_.live_load) add_group("live.", {"node", "fx", "fy", "fz"});
  add_group("ctrl.", layout_.controller_signals);
  add_group("est.", layout_.estimate);
  const long per_row = static_cast<long>(columns_.size());
  const auto reserve = static_cast<std::size_t>(
      std::clamp(expected_samples, 0L, kMaxReservedValues / std::max(per_row, 1L)));
  for (auto& c : columns_) c.reserve(reserve);
}

void Recorder::add_group(const std::string& prefix, const std::vector<std::string>& labels) {
  for (const std::string& l : labels) {
    const std::string name = prefix + l;
    if (!index_.emplace(name, names_.size()).second) {
      throw std::invalid_argument("recorder: duplicate column '" + name + "'");
    }
    names_.push_back(name);
    columns_.emplace_back();
  }
}

void Recorder::add_indexed(const std::string& prefix, int n) {
  std::vector<std::string> labels;
  for (int i = 0; i < n; ++i) labels.push_back(std::to_string(i));
  add_group(prefix, labels);
}

void Recorder::pack(const RecordedSample& s, double* row) const {
  const auto na = static_cast<std::size_t>(layout_.num_actuators);
  // Check every size first so a bad sample never leaves a ragged row.
  auto size_of = [](const Eigen::VectorXd* v) { return v ? static_cast<std::size_t>(v->size()) : 0; };
  struct Check { const Eigen::VectorXd* v; std::size_t n; const char* group; };
  const Check checks[] = {
      {s.true_state, layout_.true_state.size(), "true_state"},
      {s.measurements, layout_.measurements.size(), "measurements"},
      {s.reference, static_cast<std::size_t>(layout_.reference_size), "reference"},
      {s.command, na, "command"},
      {s.disturbance, na, "disturbance"},
      {s.applied, na, "applied torque"},
      {s.live_load, layout_.live_load ? std::size_t{4} : 0, "live load"},
      {s.controller_signals, layout_.controller_signals.size(), "controller signals"},
      {s.estimate, layout_.estimate.size(), "estimate"},
  };
  for (const Check& c : checks) {
    if (size_of(c.v) != c.n) {
      throw std::invalid_argument(std::string("recorder: ") + c.group + " has " +
                                  std::to_string(size_of(c.v)) + " values, the layout has " +
                                  std::to_string(c.n));
    }
  }
  std::size_t col = 0;
  row[col++] = s.t;
  for (const Check& c : checks) {
    if (!c.v) continue;
    for (Eigen::Index i = 0; i < c.v->size(); ++i) row[col++] = (*c.v)[i];
  }
}

void Recorder::record_row(const double* row) {
  for (std::size_t c = 0; c < columns_.size(); ++c) columns_[c].push_back(row[c]);
  ++rows_;
}

void Recorder::record(const RecordedSample& s) {
  scratch_.resize(columns_.size());
  pack(s, scratch_.data());
  record_row(scratch_.data());
}

bool Recorder::has_column(std::string_view name) const {
  return index_.find(std::string(name)) != index_.end();
}

std::size_t Recorder::index_of(std::string_view name) const {
  auto it = index_.find(std::string(name));
  if (it == index_.end()) {
    std::string list;
    for (const std::string& n : names_) list += (list.empty() ? "" : ", ") + n;
    throw std::out_of_range("recorder: no column '" + std::string(name) + "' (columns: " + list +
                            ")");
  }
  return it->second;
}

Eigen::VectorXd Recorder::column(std::string_view name) const {
  const std::vector<double>& c = columns_[index_of(name)];
  return Eigen::Map<const Eigen::VectorXd>(c.data(), static_cast<Eigen::Index>(c.size()));
}

void Recorder::copy_row(long row, double* out) const {
  if (row < 0 || row >= rows_) throw std::out_of_range("Recorder::copy_row: row " + std::to_string(row) + " of " + std::to_string(rows_));
  for (std::size_t c = 0; c < columns_.size(); ++c) out[c] = columns_[c][static_cast<std::size_t>(row)];
}

double Recorder::value(long row, std::string_view name) const {
  const std::vector<double>& c = columns_[index_of(name)];
  if (row < 0 || row >= rows_) {
    throw std::out_of_range("recorder: row " + std::to_string(row) + " out of range [0, " +
                            std::to_string(rows_) + ")");
  }
  return c[static_cast<std::size_t>(row)];
}

void Recorder::write_csv(std::ostream& out) const {
  for (std::size_t c = 0; c < names_.size(); ++c) out << (c ? "," : "") << csv_field(names_[c]);
  out << '\n';
  std::vector<double> row(columns_.size());
  std::string line;
  for (long r = 0; r < rows_; ++r) {
    for (std::size_t c = 0; c < columns_.size(); ++c) row[c] = columns_[c][static_cast<std::size_t>(r)];
    line.clear();
    append_csv_row(line, row.data(), row.size());
    out << line;
  }
}

void append_csv_row(std::string& out, const double* row, std::size_t n) {
  char buf[64];  // the longest shortest-form double is 24 characters
  for (std::size_t c = 0; c < n; ++c) {
    if (c) out += ',';
    const auto res = std::to_chars(buf, buf + sizeof buf, row[c]);
    out.append(buf, res.ptr);
  }
  out += '\n';
}

void Recorder::write_csv(const std::string& path) const {
  std::ofstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("recorder: cannot open '" + path + "' for writing");
  write_csv(f);
  f.flush();
  if (!f) throw std::runtime_error("recorder: failed writing '" + path + "'");
}

}  // namespace flexlab
