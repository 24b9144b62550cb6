#include "server/run_series.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string_view>

#include "model/field_error.h"

namespace flexlab {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    out.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) return out;
    start = comma + 1;
  }
}

double parse(std::string_view s) {
  double v = kNaN;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() ? v : kNaN;
}

// A row's t: its first field.
double first_field(const std::string& line) { return parse(std::string_view(line).substr(0, line.find(','))); }

// The fields of `line` at the ascending indices `want` (NaN past the line's end), and t (field 0).
void fields(const std::string& line, const std::vector<std::size_t>& want, double& t, std::vector<double>& out) {
  std::size_t field = 0, start = 0, next = 0;
  out.assign(want.size(), kNaN);
  t = kNaN;
  while (start <= line.size()) {
    const std::size_t comma = std::min(line.find(',', start), line.size());
    const std::string_view f(line.data() + start, comma - start);
    if (field == 0) t = parse(f);
    while (next < want.size() && want[next] == field) out[next++] = parse(f);
    if (next == want.size() && field > 0) return;
    start = comma + 1;
    ++field;
  }
}

// The last non-empty line's t, read from the file's end.
double last_time(std::ifstream& in) {
  in.clear();
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  const std::streamoff back = std::min<std::streamoff>(size, 1 << 16);
  std::string tail(static_cast<std::size_t>(back), '\0');
  in.seekg(size - back);
  in.read(tail.data(), back);
  while (!tail.empty() && (tail.back() == '\n' || tail.back() == '\r')) tail.pop_back();
  const std::size_t nl = tail.rfind('\n');
  return first_field(nl == std::string::npos ? tail : tail.substr(nl + 1));
}

struct Bucket {
  double t_first = kNaN, t_last = kNaN;
  std::vector<double> lo, hi;
  std::vector<long> ilo, ihi;  // the row of each extreme (which comes first)
};

// The header's names; `in` is left at the first data row.
std::vector<std::string> read_header(std::ifstream& in, const std::string& csv_path) {
  std::string header;
  if (!in || !std::getline(in, header)) throw std::runtime_error("cannot read " + csv_path);
  if (!header.empty() && header.back() == '\r') header.pop_back();
  return split(header);
}

}  // namespace

std::vector<std::string> run_csv_columns(const std::string& csv_path) {
  std::ifstream in(csv_path);
  return read_header(in, csv_path);
}

RunSeries read_run_series(const std::string& csv_path, const RunSeriesRequest& req, const std::function<void()>& check) {
  std::ifstream in(csv_path);
  const std::vector<std::string> names = read_header(in, csv_path);
  if (names.empty() || names[0] != "t") throw std::runtime_error(csv_path + ": the first column is not t");
  // Each asked column's index, and the indices in ascending order for one left-to-right scan.
  // (the minus column, when given, is read last: index[n])
  const std::size_t n = req.columns.size();
  std::vector<std::size_t> index(n + (req.minus.empty() ? 0 : 1));
  for (std::size_t c = 0; c < index.size(); ++c) {
    const std::string& name = c < n ? req.columns[c] : req.minus;
    const auto it = std::find(names.begin() + 1, names.end(), name);
    if (it == names.end()) {
      throw FieldError(c < n ? "columns[" + std::to_string(c) + "]" : "minus", "no column '" + name + "' in this run's CSV");
    }
    index[c] = static_cast<std::size_t>(it - names.begin());
  }
  std::vector<std::size_t> order(index.size());
  for (std::size_t c = 0; c < order.size(); ++c) order[c] = c;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return index[a] < index[b]; });
  std::vector<std::size_t> sorted(index.size());
  for (std::size_t k = 0; k < order.size(); ++k) sorted[k] = index[order[k]];

  std::string line;
  const std::streampos data = in.tellg();
  double t_first = kNaN;
  if (std::getline(in, line)) t_first = first_field(line);
  const double t_last = last_time(in);
  RunSeries out;
  out.columns = req.columns;
  out.values.assign(req.columns.size(), {});
  const double t0 = std::max(req.from, t_first), t1 = std::min(req.to, t_last);
  if (!(t0 <= t1)) return out;  // nothing in range (or an empty file)

  const std::size_t nb = std::max<std::size_t>(1, req.points / 2);
  std::vector<Bucket> buckets(nb);
  const auto bucket_of = [&](double t) {
    if (!(t1 > t0)) return std::size_t{0};
    return std::min(nb - 1, static_cast<std::size_t>((t - t0) / (t1 - t0) * static_cast<double>(nb)));
  };
  in.clear();
  in.seekg(data);
  std::vector<double> raw_t, got, v(index.size());
  std::vector<std::vector<double>> raw(req.columns.size());
  long row = 0;
  double t = 0;
  while (std::getline(in, line)) {
    if ((++row & 4095) == 0 && check) check();
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    fields(line, sorted, t, got);
    if (!(t >= t0 && t <= t1)) continue;
    for (std::size_t k = 0; k < order.size(); ++k) v[order[k]] = got[k];
    if (v.size() > n) {  // the difference, row by row: the envelope below is the difference's
      for (std::size_t c = 0; c < n; ++c) v[c] -= v[n];
    }
    ++out.rows;
    if (out.rows <= req.points) {  // every row while they fit
      raw_t.push_back(t);
      for (std::size_t c = 0; c < n; ++c) raw[c].push_back(v[c]);
    }
    Bucket& b = buckets[bucket_of(t)];
    if (b.lo.empty()) {
      b.t_first = t;
      b.lo.assign(n, std::numeric_limits<double>::infinity());
      b.hi.assign(n, -std::numeric_limits<double>::infinity());
      b.ilo.assign(n, -1);
      b.ihi.assign(n, -1);
    }
    b.t_last = t;
    for (std::size_t c = 0; c < n; ++c) {
      if (v[c] < b.lo[c]) { b.lo[c] = v[c]; b.ilo[c] = row; }
      if (v[c] > b.hi[c]) { b.hi[c] = v[c]; b.ihi[c] = row; }
    }
  }
  if (out.rows <= req.points) {
    out.t = std::move(raw_t);
    out.values = std::move(raw);
    return out;
  }
  out.decimated = true;
  for (const Bucket& b : buckets) {
    if (b.lo.empty()) continue;  // no row in this bucket's time
    out.t.push_back(b.t_first);
    out.t.push_back(b.t_last);
    for (std::size_t c = 0; c < n; ++c) {
      if (b.ilo[c] < 0) {  // only NaNs
        out.values[c].push_back(kNaN);
        out.values[c].push_back(kNaN);
      } else if (b.ilo[c] <= b.ihi[c]) {
        out.values[c].push_back(b.lo[c]);
        out.values[c].push_back(b.hi[c]);
      } else {
        out.values[c].push_back(b.hi[c]);
        out.values[c].push_back(b.lo[c]);
      }
    }
  }
  return out;
}

}  // namespace flexlab
