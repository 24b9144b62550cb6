#include "server/run_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "hardware/experiment/plot_layout.h"
#include "model/json_fields.h"
#include "server/run_series.h"

namespace flexlab {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kWidth = 800, kHeight = 420;
constexpr int kLeft = 70, kRight = 20, kTop = 36, kBottom = 96;  // the plot area's margins [px]
const char* const kColours[] = {"#2060c0", "#c04040", "#208040", "#a060c0", "#e09020", "#606060", "#20a0a0", "#a0a020"};

std::string xml(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '&') out += "&amp;";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

std::string num(double v, int digits = 6) {
  char b[32];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

// Significant digits that tell ticks `step` apart near `v` (a constant's band is narrow).
int tick_digits(double lo, double hi, double step) {
  const double big = std::max({std::abs(lo), std::abs(hi), step});
  return std::clamp(static_cast<int>(std::floor(std::log10(big / step))) + 2, 3, 15);
}
double tick_step(double lo, double hi) {
  const double raw = (hi - lo) / 5, p = std::pow(10.0, std::floor(std::log10(raw)));
  return raw / p < 1.5 ? p : raw / p < 3.5 ? 2 * p : raw / p < 7.5 ? 5 * p : 10 * p;
}

// Ticks at 1, 2 or 5 × 10^k covering [lo, hi], about five of them.
std::vector<double> ticks(double lo, double hi) {
  const double step = tick_step(lo, hi);
  std::vector<double> out;
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) out.push_back(std::abs(v) < 1e-12 * step ? 0 : v);
  return out;
}

}  // namespace

std::string svg_chart(const std::string& title, const std::string& unit, const std::vector<PlotCurve>& curves) {
  double t0 = std::numeric_limits<double>::infinity(), t1 = -t0, y0 = t0, y1 = -t0;
  for (const PlotCurve& c : curves) {
    for (std::size_t i = 0; i < c.t.size(); ++i) {
      if (!std::isfinite(c.y[i])) continue;
      t0 = std::min(t0, c.t[i]), t1 = std::max(t1, c.t[i]);
      y0 = std::min(y0, c.y[i]), y1 = std::max(y1, c.y[i]);
    }
  }
  if (!(t1 > t0)) t0 = 0, t1 = std::isfinite(t1) && t1 > 0 ? t1 : 1;
  if (!(y1 > y0)) {  // a constant (or nothing): a band about it
    const double m = std::isfinite(y0) ? y0 : 0, h = std::max(1e-9, std::abs(m) * 0.1);
    y0 = m - h, y1 = m + h;
  }
  const double pad = 0.05 * (y1 - y0);
  y0 -= pad, y1 += pad;
  const double w = kWidth - kLeft - kRight, h = kHeight - kTop - kBottom;
  const auto X = [&](double t) { return kLeft + (t - t0) / (t1 - t0) * w; };
  const auto Y = [&](double y) { return kTop + (y1 - y) / (y1 - y0) * h; };
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << kWidth << "\" height=\"" << kHeight << "\" viewBox=\"0 0 "
    << kWidth << ' ' << kHeight << "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  s << "<title>" << xml(title) << "</title>\n<rect width=\"100%\" height=\"100%\" fill=\"#fff\"/>\n";
  s << "<text x=\"" << kWidth / 2 << "\" y=\"20\" text-anchor=\"middle\" font-size=\"14\" font-weight=\"bold\">" << xml(title) << "</text>\n";
  s << "<g class=\"axes\" stroke=\"#ddd\">\n";
  const int tdigits = tick_digits(t0, t1, tick_step(t0, t1)), ydigits = tick_digits(y0, y1, tick_step(y0, y1));
  for (const double v : ticks(t0, t1)) {
    s << "<line x1=\"" << num(X(v)) << "\" x2=\"" << num(X(v)) << "\" y1=\"" << kTop << "\" y2=\"" << kTop + h << "\"/>"
      << "<text x=\"" << num(X(v)) << "\" y=\"" << kTop + h + 16 << "\" text-anchor=\"middle\" stroke=\"none\" fill=\"#333\">" << num(v, tdigits) << "</text>\n";
  }
  for (const double v : ticks(y0, y1)) {
    s << "<line x1=\"" << kLeft << "\" x2=\"" << kLeft + w << "\" y1=\"" << num(Y(v)) << "\" y2=\"" << num(Y(v)) << "\"/>"
      << "<text x=\"" << kLeft - 6 << "\" y=\"" << num(Y(v) + 4) << "\" text-anchor=\"end\" stroke=\"none\" fill=\"#333\">" << num(v, ydigits) << "</text>\n";
  }
  s << "</g>\n<rect x=\"" << kLeft << "\" y=\"" << kTop << "\" width=\"" << w << "\" height=\"" << h << "\" fill=\"none\" stroke=\"#888\"/>\n";
  s << "<text x=\"" << kLeft + w / 2 << "\" y=\"" << kTop + h + 34 << "\" text-anchor=\"middle\">t [s]</text>\n";
  s << "<text transform=\"translate(16 " << kTop + h / 2 << ") rotate(-90)\" text-anchor=\"middle\">" << xml(unit.empty() ? "value" : unit)
    << "</text>\n";
  for (std::size_t k = 0; k < curves.size(); ++k) {
    const PlotCurve& c = curves[k];
    const char* colour = kColours[k % std::size(kColours)];
    // NaNs break the line: one polyline per finite run of points, all of this curve's class.
    std::string pts;
    const auto flush = [&] {
      if (!pts.empty()) {
        s << "<polyline class=\"curve\" data-run=\"" << xml(c.run) << "\" data-column=\"" << xml(c.column) << "\" fill=\"none\" stroke=\""
          << colour << "\" stroke-width=\"1.3\" points=\"" << pts << "\"/>\n";
      }
      pts.clear();
    };
    for (std::size_t i = 0; i < c.t.size(); ++i) {
      if (!std::isfinite(c.y[i])) { flush(); continue; }
      pts += num(X(c.t[i]), 7) + "," + num(Y(c.y[i]), 7) + " ";
    }
    flush();
    const int ly = kHeight - 42 + 14 * static_cast<int>(k / 3), lx = kLeft + 240 * static_cast<int>(k % 3);
    s << "<line x1=\"" << lx << "\" x2=\"" << lx + 18 << "\" y1=\"" << ly - 4 << "\" y2=\"" << ly - 4 << "\" stroke=\"" << colour
      << "\" stroke-width=\"2\"/><text x=\"" << lx + 22 << "\" y=\"" << ly << "\">" << xml(c.run + " " + c.column) << "</text>\n";
  }
  s << "</svg>\n";
  return s.str();
}

std::vector<std::string> plot_run_dir(const std::string& run_dir, const std::string& out_dir) {
  fs::path summary_file;
  for (const auto& e : fs::directory_iterator(run_dir)) {
    const std::string n = e.path().filename().string();
    if (n.size() >= 12 && n.compare(n.size() - 12, 12, "summary.json") == 0) summary_file = e.path();
  }
  if (summary_file.empty()) throw std::runtime_error(run_dir + ": no *summary.json (a `flexlab run --out` folder or a results folder)");
  const json summary = json_load_file(summary_file.string());
  const std::string name = summary.at("name");
  std::vector<std::string> labels;
  for (const json& r : summary.at("runs")) labels.push_back(r.at("run"));
  const auto csv = [&](const std::string& label) {
    const fs::path p = fs::path(run_dir) / (name + "_" + label + ".csv");
    if (!fs::exists(p)) throw std::runtime_error(p.string() + ": missing");
    return p.string();
  };
  json plots = summary.value("plots", json::array());
  if (plots.empty() && !labels.empty()) {  // none named: the mechanism's angle and torque, or the cable robot's pose
    const std::vector<std::string> cols = run_csv_columns(csv(labels[0]));
    const auto has = [&](const char* c) { return std::find(cols.begin(), cols.end(), c) != cols.end(); };
    json named = json::array();
    if (has("true.q")) {
      named.push_back({{"title", name + ": joint angle"}, {"columns", has("ref.0") ? json{"true.q", "ref.0"} : json{"true.q"}},
                       {"scale", 180 / M_PI}, {"unit", "deg"}});
    } else if (has("true.x")) {
      named.push_back({{"title", name + ": pose"}, {"columns", {"true.x", "true.y"}}, {"scale", 1000.0}, {"unit", "mm"}});
    }
    if (has("tau.0")) named.push_back({{"title", name + ": motor torque"}, {"columns", {"tau.0"}}, {"unit", "N·m"}});
    plots = plot_layouts(json{{"plots", named}}, "default");  // the defaults filled in as for a config's
  }
  fs::create_directories(out_dir);
  const double tau_e = summary.contains("equilibrium_torque") && !summary["equilibrium_torque"].empty()
                           ? summary["equilibrium_torque"][0].get<double>() : 0.0;
  std::vector<std::string> written;
  for (std::size_t k = 0; k < plots.size(); ++k) {
    const json& p = plots[k];
    std::vector<std::string> runs = p.at("runs").get<std::vector<std::string>>();
    if (runs.empty()) runs = labels;
    const double scale = p.at("scale"), offset = p.at("minus_equilibrium_torque").get<bool>() ? tau_e : 0.0;
    std::vector<PlotCurve> curves;
    for (const std::string& label : runs) {
      if (std::find(labels.begin(), labels.end(), label) == labels.end()) {
        throw std::runtime_error(name + ": plots[" + std::to_string(k) + "] names run '" + label + "', which it does not have");
      }
      RunSeriesRequest req;
      req.columns = p.at("columns").get<std::vector<std::string>>();
      const std::string minus = p.at("minus");
      req.minus = minus;  // subtracted row by row, before any bucketing (run_series.h)
      req.points = 2 * kWidth;
      RunSeries series;
      try {
        series = read_run_series(csv(label), req);
      } catch (const std::invalid_argument& e) {
        throw std::runtime_error(name + " " + label + ": plots[" + std::to_string(k) + "]: " + e.what());
      }
      for (std::size_t c = 0; c < req.columns.size(); ++c) {
        PlotCurve curve{label, req.columns[c] + (minus.empty() ? "" : " - " + minus), series.t, series.values[c]};
        for (double& y : curve.y) y = y * scale - offset;
        curves.push_back(std::move(curve));
      }
    }
    const fs::path file = fs::path(out_dir) / (name + "_plot" + std::to_string(k + 1) + ".svg");
    std::ofstream(file) << svg_chart(p.at("title"), p.at("unit"), curves);
    written.push_back(file.string());
  }
  return written;
}

}  // namespace flexlab
