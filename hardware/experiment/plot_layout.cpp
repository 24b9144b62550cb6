#include "hardware/experiment/plot_layout.h"

#include "model/json_fields.h"

namespace flexlab {

using nlohmann::json;

namespace {

// A CSV column name or a run label: 1 … 128 printable ASCII characters, no comma.
std::string plain_name(const json& v, const std::string& path) {
  if (!v.is_string()) json_error(path, std::string("must be a string, got ") + v.type_name());
  const std::string& s = v.get_ref<const std::string&>();
  bool ok = !s.empty() && s.size() <= 128;
  for (const char c : s) ok = ok && c > ' ' && c <= '~' && c != ',';
  if (!ok) json_error(path, "must be 1 to 128 printable ASCII characters without a comma");
  return s;
}

std::vector<std::string> names(const json& p, const char* key, const std::string& path, std::size_t max) {
  const json& a = json_require(p, key, path);
  const std::string ap = path + "." + key;
  if (!a.is_array() || a.empty() || a.size() > max) {
    json_error(ap, "must be an array of 1 to " + std::to_string(max) + " names");
  }
  std::vector<std::string> out;
  for (std::size_t i = 0; i < a.size(); ++i) out.push_back(plain_name(a[i], ap + "[" + std::to_string(i) + "]"));
  return out;
}

}  // namespace

json plot_layouts(const json& config, const std::string& path) {
  json out = json::array();
  const json* plots = json_member(config, "plots");
  if (!plots) return out;
  const std::string pp = path + ".plots";
  if (!plots->is_array() || plots->size() > kMaxPlots) json_error(pp, "must be an array of at most " + std::to_string(kMaxPlots) + " plots");
  for (std::size_t i = 0; i < plots->size(); ++i) {
    const json& p = (*plots)[i];
    const std::string ip = pp + "[" + std::to_string(i) + "]";
    json_check_keys(p, ip, {"title", "columns", "minus", "scale", "unit", "minus_equilibrium_torque", "runs"});
    json one = {{"title", json_string(p, "title", ip)},
                {"columns", names(p, "columns", ip, kMaxPlotColumns)},
                {"minus", json_member(p, "minus") ? plain_name(p["minus"], ip + ".minus") : std::string()},
                {"scale", json_number(p, "scale", ip, 1.0)},
                {"unit", json_string(p, "unit", ip, "")},
                {"minus_equilibrium_torque", json_bool(p, "minus_equilibrium_torque", ip, false)},
                {"runs", json::array()}};
    if (one["scale"].get<double>() == 0) json_error(ip + ".scale", "must not be 0");
    if (json_member(p, "runs")) one["runs"] = names(p, "runs", ip, 64);
    out.push_back(std::move(one));
  }
  return out;
}

}  // namespace flexlab
