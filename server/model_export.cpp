#include "server/model_export.h"

#include <cmath>
#include <cstdlib>
#include <numbers>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "control/frequency_response.h"
#include "control/state_space.h"
#include "model/linearize.h"
#include "model/modes.h"
#include "server/http_reply.h"

namespace flexlab {

namespace {

using nlohmann::json;

json matrix_json(const Eigen::MatrixXd& M) {
  json rows = json::array();
  for (int i = 0; i < M.rows(); ++i) {
    rows.push_back(std::vector<double>(M.cols()));
    for (int j = 0; j < M.cols(); ++j) rows[i][j] = M(i, j);
  }
  return rows;
}

void matrix_csv(std::ostream& out, const std::string& name, const Eigen::MatrixXd& M,
                const std::vector<std::string>& rows, const std::vector<std::string>& cols) {
  out << name << ",";
  for (const auto& c : cols) out << "," << c;
  out << "\n";
  for (int i = 0; i < M.rows(); ++i) {
    out << name << "," << rows[i];
    for (int j = 0; j < M.cols(); ++j) out << "," << M(i, j);
    out << "\n";
  }
}

std::vector<double> vec(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

}  // namespace

ExportFormat export_format(const std::string& s, const std::string& field) {
  if (s == "json") return ExportFormat::json;
  if (s == "csv") return ExportFormat::csv;
  throw std::invalid_argument(field + ": expected json or csv, got " + s);
}

std::vector<std::string> comma_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

std::vector<double> number_list(const std::string& s, int n, const std::string& field) {
  std::vector<double> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double d = std::strtod(item.c_str(), &end);
    if (item.empty() || end == item.c_str() || *end != '\0' || !std::isfinite(d)) {
      throw std::invalid_argument(field + ": \"" + item + "\" is not a finite number");
    }
    v.push_back(d);
  }
  if (n >= 0 && static_cast<int>(v.size()) != n) {
    throw std::invalid_argument(field + ": expected " + std::to_string(n) + " number(s), got " +
                                std::to_string(v.size()));
  }
  return v;
}

Eigen::VectorXd angles_from_degrees(const std::string& s, int n, const std::string& field) {
  std::vector<double> v = number_list(s, -1, field);
  if (static_cast<int>(v.size()) != n) {
    throw std::invalid_argument(field + ": the mechanism has " + std::to_string(n) + " joint(s), got " +
                                std::to_string(v.size()) + " angle(s)");
  }
  return Eigen::Map<Eigen::VectorXd>(v.data(), n) * (std::numbers::pi / 180.0);
}

std::string linear_model_text(const Mechanism& m, const Eigen::VectorXd& q,
                              const std::vector<std::string>& outputs, ExportFormat f) {
  const LinearModel lm = linearize(m, q, outputs);
  std::ostringstream out;
  out.precision(17);
  if (f == ExportFormat::csv) {
    matrix_csv(out, "F", lm.F, lm.state_labels, lm.state_labels);
    matrix_csv(out, "G", lm.G, lm.state_labels, lm.input_labels);
    matrix_csv(out, "H", lm.H, lm.output_labels, lm.state_labels);
    matrix_csv(out, "D", lm.D, lm.output_labels, lm.input_labels);
    matrix_csv(out, "x_e", lm.equilibrium.x, lm.state_labels, {"value"});
    matrix_csv(out, "v_e", lm.input_e, lm.input_labels, {"value"});
    return out.str();
  }
  const json j = {{"mechanism", m.name}, {"q_rad", vec(q)}, {"state_labels", lm.state_labels},
                  {"input_labels", lm.input_labels}, {"output_labels", lm.output_labels},
                  {"F", matrix_json(lm.F)}, {"G", matrix_json(lm.G)}, {"H", matrix_json(lm.H)},
                  {"D", matrix_json(lm.D)}, {"x_e", vec(lm.equilibrium.x)}, {"input_e", vec(lm.input_e)},
                  {"units", "SI: m, rad, s, N, N·m"}};
  return json_text(j, 1) + "\n";
}

std::string modes_text(const Mechanism& m, const Eigen::VectorXd& q, long count, ExportFormat f) {
  const LinearModel lm = linearize(m, q);
  const std::vector<Mode> modes = modal_analysis(lm);
  const long n = static_cast<long>(modes.size());
  count = count <= 0 ? n : std::min(count, n);
  std::vector<std::string> coords;
  for (int i = 0; i < m.num_free(); ++i) coords.push_back(m.free_label(i));
  for (const auto& j : m.joints) coords.push_back(j.name);
  std::ostringstream out;
  out.precision(12);
  if (f == ExportFormat::csv) {
    out << "mode,re_lambda,im_lambda,frequency_rad_s,frequency_hz,damping";
    for (const auto& c : coords) out << "," << c;
    out << "\n";
    for (long i = 0; i < count; ++i) {
      const Mode& md = modes[static_cast<std::size_t>(i)];
      out << i + 1 << "," << md.eigenvalue.real() << "," << md.eigenvalue.imag() << "," << md.frequency
          << "," << md.frequency / (2 * std::numbers::pi) << "," << md.damping;
      for (int k = 0; k < md.shape.size(); ++k) out << "," << md.shape[k];
      out << "\n";
    }
    return out.str();
  }
  json j = {{"mechanism", m.name}, {"coordinates", coords}, {"modes", json::array()}};
  for (long i = 0; i < count; ++i) {
    const Mode& md = modes[static_cast<std::size_t>(i)];
    j["modes"].push_back({{"eigenvalue", {md.eigenvalue.real(), md.eigenvalue.imag()}},
                          {"frequency_rad_s", md.frequency},
                          {"frequency_hz", md.frequency / (2 * std::numbers::pi)},
                          {"damping", md.damping}, {"oscillatory", md.oscillatory},
                          {"shape", vec(md.shape)}});
  }
  return json_text(j, 1) + "\n";
}

void validate(const BodeGrid& g) {
  if (!std::isfinite(g.w_min) || g.w_min <= 0 || g.w_min > 1e7) {
    throw std::invalid_argument("w_min: expected a frequency in (0, 1e7] rad/s");
  }
  if (!std::isfinite(g.w_max) || g.w_max <= g.w_min || g.w_max > 1e7) {
    throw std::invalid_argument("w_max: expected a frequency above w_min, at most 1e7 rad/s");
  }
  if (g.points < 2 || g.points > 5000) throw std::invalid_argument("points: expected 2 … 5000");
}

std::string bode_text(const Mechanism& m, const Eigen::VectorXd& q, const std::vector<std::string>& outputs,
                      const std::string& input, const BodeGrid& grid, ExportFormat f) {
  validate(grid);
  if (outputs.empty()) throw std::invalid_argument("outputs: at least one state label");
  const LinearModel lm = linearize(m, q, outputs);
  const auto in = input.empty() ? lm.input_labels.begin()
                                : std::find(lm.input_labels.begin(), lm.input_labels.end(), input);
  if (in == lm.input_labels.end()) throw std::invalid_argument("input: unknown input " + input);
  const int j = static_cast<int>(in - lm.input_labels.begin());
  const StateSpace sys = state_space(lm.F, lm.G, lm.H, lm.D);
  const Eigen::VectorXd w = logspace(std::log10(grid.w_min), std::log10(grid.w_max), grid.points);
  std::vector<Bode> curves;
  for (int i = 0; i < static_cast<int>(outputs.size()); ++i) curves.push_back(bode(sys, i, j, w));

  Eigen::VectorXcd poles = Eigen::EigenSolver<Eigen::MatrixXd>(lm.F, false).eigenvalues();
  std::sort(poles.data(), poles.data() + poles.size(), [](const std::complex<double>& a, const std::complex<double>& b) {
    return std::abs(a.imag()) != std::abs(b.imag()) ? std::abs(a.imag()) < std::abs(b.imag())
                                                    : a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
  std::ostringstream out;
  out.precision(12);
  if (f == ExportFormat::csv) {
    out << "omega_rad_s";
    for (const auto& o : outputs) out << "," << o << "_mag_db," << o << "_phase_deg";
    out << "\n";
    for (int k = 0; k < w.size(); ++k) {
      out << w[k];
      for (const Bode& b : curves) out << "," << b.magnitude_db[k] << "," << b.phase_deg[k];
      out << "\n";
    }
    return out.str();
  }
  json j_out = {{"mechanism", m.name}, {"q_rad", vec(q)}, {"input", *in}, {"outputs", json::array()},
                {"omega_rad_s", vec(w)}, {"poles", json::array()},
                {"units", "omega rad/s; magnitude dB of [output unit]/[input unit]; phase deg, continuous along omega"}};
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    j_out["outputs"].push_back({{"label", outputs[i]}, {"magnitude_db", vec(curves[i].magnitude_db)},
                                {"phase_deg", vec(curves[i].phase_deg)}});
  }
  for (const auto& p : poles) j_out["poles"].push_back({p.real(), p.imag()});
  return json_text(j_out, 1) + "\n";
}

}  // namespace flexlab
