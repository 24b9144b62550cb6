#include "hardware/experiment/column_units.h"

#include <algorithm>
#include <map>

namespace flexlab {

namespace {

bool starts_with(const std::string& s, const std::string& p) { return s.compare(0, p.size(), p) == 0; }

std::string unit_of_state(const std::string& label, const std::vector<std::string>& labels,
                          const std::vector<std::string>& units) {
  const auto it = std::find(labels.begin(), labels.end(), label);
  const auto i = static_cast<std::size_t>(it - labels.begin());
  return it == labels.end() || i >= units.size() ? "" : units[i];
}

}  // namespace

std::string signal_unit(const std::string& s, const std::vector<std::string>& state_labels,
                        const std::vector<std::string>& state_units) {
  static const std::map<std::string, std::string> known = {
      {"saturated", "1"},     {"e", "rad"},          {"p_term", "N·m"},       {"i_term", "N·m"},
      {"d_term", "N·m"},      {"u_unsat", "N·m"},    {"mpc.status", "1"},     {"mpc.iterations", "1"},
      {"mpc.active", "1"},    {"mpc.solve_us", "µs"}, {"mpc.d_u", "N·m"},      {"mpc.slack", ""},
      {"force.raw", "N"},     {"force.estimate", "N"}, {"hybrid.delta", "rad"}, {"p_hat.x", "m"},
      {"p_hat.y", "m"},       {"p_hat.theta", "rad"}, {"v_hat.x", "m/s"},      {"v_hat.y", "m/s"},
      {"v_hat.omega", "rad/s"}, {"F.x", "N"},        {"F.y", "N"},            {"F.M", "N·m"},
      {"lambda", "N"},        {"margin", "N"},       {"feasible", "1"},       {"fk_residual", "m"},
      {"slack_cable", "1"}};
  if (const auto it = known.find(s); it != known.end()) return it->second;
  if (s.size() > 10 && s.compare(s.size() - 10, 10, ".saturated") == 0) return "1";  // <law>.saturated
  if (s.size() > 1 && s[0] == 'T' && std::all_of(s.begin() + 1, s.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return "N";  // a cable tension T<i>
  if (starts_with(s, "e.")) return unit_of_state(s.substr(2), state_labels, state_units);
  return "";
}

std::vector<std::string> column_units(const std::vector<std::string>& columns,
                                      const std::vector<std::string>& state_labels,
                                      const std::vector<std::string>& state_units,
                                      const std::vector<std::string>& reference_units) {
  std::vector<std::string> out;
  out.reserve(columns.size());
  for (const std::string& c : columns) {
    const auto dot = c.find('.');
    const std::string group = dot == std::string::npos ? c : c.substr(0, dot);
    const std::string rest = dot == std::string::npos ? "" : c.substr(dot + 1);
    if (c == "t") {
      out.push_back("s");
    } else if (group == "true" || group == "y" || group == "est") {
      out.push_back(unit_of_state(rest, state_labels, state_units));
    } else if (group == "ref") {
      const bool index = !rest.empty() && std::all_of(rest.begin(), rest.end(), [](char ch) { return ch >= '0' && ch <= '9'; });
      const std::size_t i = index && rest.size() < 6 ? std::stoul(rest) : reference_units.size();
      out.push_back(i < reference_units.size() ? reference_units[i] : "");
    } else if (group == "cmd" || group == "dist" || group == "tau") {
      out.push_back("N·m");
    } else if (group == "live") {
      out.push_back(rest == "node" ? "1" : "N");
    } else if (group == "ctrl") {
      out.push_back(signal_unit(rest, state_labels, state_units));
    } else {
      out.push_back("");
    }
  }
  return out;
}

}  // namespace flexlab
