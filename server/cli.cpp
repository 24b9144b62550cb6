#include "server/cli.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "hardware/experiment.h"
#include "model/json_fields.h"
#include "model/linearize.h"
#include "model/mechanism.h"
#include "model/modes.h"
#include "model/plant.h"

namespace flexlab {

namespace {

using nlohmann::json;

const char* kUsage = R"(usage:
  flexlab run <experiment.json | name> [--out DIR]
      Runs an experiment (config/experiments/<name>.json); writes one CSV per
      plant (every control-period sample, labelled columns) and a JSON summary.
  flexlab linearize --mechanism <name | file> --q DEG[,DEG…] [--outputs q,u19,…]
                    [--format json|csv]
      Linear model about the static equilibrium: F, G, H, D, u_e, τ_e.
  flexlab modes --mechanism <name | file> --q DEG[,DEG…] [--count N] [--format json|csv]
      Eigenvalues, natural frequencies [rad/s, Hz], damping, mode shapes (u7 … q).
common options:
  --config-dir DIR   where mechanisms/ and experiments/ live (default: the source tree's config/)
exit codes: 0 ok, 1 the run failed (divergence, solver failure), 2 bad arguments or config.
)";

struct UsageError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

struct Args {
  std::string command;
  std::vector<std::string> positional;
  std::map<std::string, std::string> options;
};

Args parse_args(int argc, char** argv, const std::vector<std::string>& known) {
  Args a;
  if (argc < 2) throw UsageError("missing command");
  a.command = argv[1];
  for (int i = 2; i < argc; ++i) {
    std::string s = argv[i];
    if (s.rfind("--", 0) == 0) {
      const std::string key = s.substr(2);
      if (std::find(known.begin(), known.end(), key) == known.end()) {
        throw UsageError("unknown option --" + key);
      }
      if (i + 1 >= argc) throw UsageError("--" + key + ": missing value");
      a.options[key] = argv[++i];
    } else {
      a.positional.push_back(s);
    }
  }
  return a;
}

std::string config_dir(const Args& a) {
  if (a.options.count("config-dir")) return a.options.at("config-dir");
  if (const char* env = std::getenv("FLEXLAB_CONFIG_DIR")) return env;
  return FLEXLAB_DEFAULT_CONFIG_DIR;
}

std::string resolve(const std::string& dir, const std::string& kind, const std::string& name) {
  if (std::filesystem::exists(name)) return name;
  const std::string p = dir + "/" + kind + "/" + name + ".json";
  if (std::filesystem::exists(p)) return p;
  throw UsageError("no such file or " + kind + " name: " + name);
}

Eigen::VectorXd parse_angles_deg(const std::string& s, int n) {
  std::vector<double> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double d = std::strtod(item.c_str(), &end);
    if (end == item.c_str() || *end != '\0' || !std::isfinite(d)) {
      throw UsageError("--q: \"" + item + "\" is not a number of degrees");
    }
    v.push_back(d);
  }
  if (static_cast<int>(v.size()) != n) {
    throw UsageError("--q: the mechanism has " + std::to_string(n) + " joint(s), got " +
                     std::to_string(v.size()) + " angle(s)");
  }
  return Eigen::Map<Eigen::VectorXd>(v.data(), n) * (std::numbers::pi / 180.0);
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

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

std::string format_of(const Args& a) {
  const std::string f = a.options.count("format") ? a.options.at("format") : "json";
  if (f != "json" && f != "csv") throw UsageError("--format: expected json or csv, got " + f);
  return f;
}

Mechanism mechanism_arg(const Args& a) {
  if (!a.options.count("mechanism")) throw UsageError("--mechanism: missing");
  return load_mechanism(resolve(config_dir(a), "mechanisms", a.options.at("mechanism")));
}

int cmd_run(const Args& a) {
  if (a.positional.size() != 1) throw UsageError("run: expected one experiment");
  const std::string dir = config_dir(a);
  const std::string file = resolve(dir, "experiments", a.positional[0]);
  const json cfg = json_load_file(file);
  const ExperimentResult r = run_experiment(cfg, dir);
  const std::string out = a.options.count("out") ? a.options.at("out") : "out";
  for (const auto& p : write_experiment_outputs(r, out)) std::cout << "wrote " << p << "\n";
  for (const auto& run : r.runs) {
    if (!run.result.ok) std::cerr << "flexlab: " << run.plant << " run failed: " << run.result.error << "\n";
  }
  std::cout << r.summary.dump(2) << "\n";
  return r.ok() ? 0 : 1;
}

int cmd_linearize(const Args& a) {
  const Mechanism m = mechanism_arg(a);
  if (!a.options.count("q")) throw UsageError("--q: missing");
  const Eigen::VectorXd q = parse_angles_deg(a.options.at("q"), m.num_joints());
  const std::vector<std::string> outputs =
      a.options.count("outputs") ? split(a.options.at("outputs")) : std::vector<std::string>{};
  const LinearModel lm = linearize(m, q, outputs);
  std::cout << std::setprecision(17);
  if (format_of(a) == "csv") {
    matrix_csv(std::cout, "F", lm.F, lm.state_labels, lm.state_labels);
    matrix_csv(std::cout, "G", lm.G, lm.state_labels, lm.input_labels);
    matrix_csv(std::cout, "H", lm.H, lm.output_labels, lm.state_labels);
    matrix_csv(std::cout, "D", lm.D, lm.output_labels, lm.input_labels);
    matrix_csv(std::cout, "x_e", lm.equilibrium.x, lm.state_labels, {"value"});
    matrix_csv(std::cout, "v_e", lm.input_e, lm.input_labels, {"value"});
  } else {
    json j = {{"mechanism", m.name},
              {"q_rad", std::vector<double>(q.data(), q.data() + q.size())},
              {"state_labels", lm.state_labels}, {"input_labels", lm.input_labels},
              {"output_labels", lm.output_labels},
              {"F", matrix_json(lm.F)}, {"G", matrix_json(lm.G)},
              {"H", matrix_json(lm.H)}, {"D", matrix_json(lm.D)},
              {"x_e", std::vector<double>(lm.equilibrium.x.data(), lm.equilibrium.x.data() + lm.equilibrium.x.size())},
              {"input_e", std::vector<double>(lm.input_e.data(), lm.input_e.data() + lm.input_e.size())},
              {"units", "SI: m, rad, s, N, N·m"}};
    std::cout << j.dump(1) << "\n";
  }
  return 0;
}

int cmd_modes(const Args& a) {
  const Mechanism m = mechanism_arg(a);
  if (!a.options.count("q")) throw UsageError("--q: missing");
  const Eigen::VectorXd q = parse_angles_deg(a.options.at("q"), m.num_joints());
  const LinearModel lm = linearize(m, q);
  const std::vector<Mode> modes = modal_analysis(lm);
  long count = static_cast<long>(modes.size());
  if (a.options.count("count")) {
    count = std::strtol(a.options.at("count").c_str(), nullptr, 10);
    if (count < 1) throw UsageError("--count: must be a positive integer");
  }
  count = std::min<long>(count, static_cast<long>(modes.size()));
  std::vector<std::string> coords;
  for (int i = 0; i < m.num_free(); ++i) coords.push_back(m.free_label(i));
  for (const auto& j : m.joints) coords.push_back(j.name);
  std::cout << std::setprecision(12);
  if (format_of(a) == "csv") {
    std::cout << "mode,re_lambda,im_lambda,frequency_rad_s,frequency_hz,damping";
    for (const auto& c : coords) std::cout << "," << c;
    std::cout << "\n";
    for (long i = 0; i < count; ++i) {
      const Mode& md = modes[i];
      std::cout << i + 1 << "," << md.eigenvalue.real() << "," << md.eigenvalue.imag() << ","
                << md.frequency << "," << md.frequency / (2 * std::numbers::pi) << "," << md.damping;
      for (int k = 0; k < md.shape.size(); ++k) std::cout << "," << md.shape[k];
      std::cout << "\n";
    }
  } else {
    json out = {{"mechanism", m.name}, {"coordinates", coords}, {"modes", json::array()}};
    for (long i = 0; i < count; ++i) {
      const Mode& md = modes[i];
      out["modes"].push_back({{"eigenvalue", {md.eigenvalue.real(), md.eigenvalue.imag()}},
                              {"frequency_rad_s", md.frequency},
                              {"frequency_hz", md.frequency / (2 * std::numbers::pi)},
                              {"damping", md.damping}, {"oscillatory", md.oscillatory},
                              {"shape", std::vector<double>(md.shape.data(), md.shape.data() + md.shape.size())}});
    }
    std::cout << out.dump(1) << "\n";
  }
  return 0;
}

}  // namespace

int run_cli(int argc, char** argv) {
  try {
    if (argc >= 2 && (std::string(argv[1]) == "help" || std::string(argv[1]) == "--help")) {
      std::cout << kUsage;
      return 0;
    }
    const Args a = parse_args(argc, argv, {"out", "mechanism", "q", "outputs", "format", "count", "config-dir"});
    if (a.command == "run") return cmd_run(a);
    if (a.command == "linearize") return cmd_linearize(a);
    if (a.command == "modes") return cmd_modes(a);
    throw UsageError("unknown command \"" + a.command + "\"");
  } catch (const UsageError& e) {
    std::cerr << "flexlab: " << e.what() << "\n" << kUsage;
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "flexlab: " << e.what() << "\n";
    return 2;
  } catch (const DivergenceError& e) {
    std::cerr << "flexlab: diverged: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "flexlab: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace flexlab
