// The shared parts of an experiment config: sensors, a variant's controller.
#include "hardware/experiment/experiment_config.h"

#include <algorithm>

#include "model/config_files.h"
#include "model/json_fields.h"

namespace flexlab {

std::vector<SensorSpec> sensors_from_json(const nlohmann::json& s, const std::vector<std::string>& labels,
                                          const std::string& path, const std::string& hint) {
  if (!s.is_array()) json_error(path, "expected an array");
  std::vector<SensorSpec> out;
  std::vector<std::string> measured;  // each sensor's measurement label, as SimRig names it
  for (size_t i = 0; i < s.size(); ++i) {
    const std::string p = path + "[" + std::to_string(i) + "]";
    if (!s[i].is_object()) json_error(p, "expected an object such as {\"state\": \"q\"}");
    json_check_keys(s[i], p, {"state", "noise_std", "quantum", "delay_samples", "derivative"});
    const std::string label = json_string(s[i], "state", p);
    const auto it = std::find(labels.begin(), labels.end(), label);
    if (it == labels.end()) json_error(p + ".state", "unknown state \"" + label + "\" (" + hint + ")");
    SensorSpec spec;
    spec.state_index = static_cast<int>(it - labels.begin());
    spec.model.noise_std = json_number(s[i], "noise_std", p, 0.0, 0.0);
    spec.model.quantum = json_number(s[i], "quantum", p, 0.0, 0.0);
    spec.model.delay_samples = static_cast<int>(json_integer(s[i], "delay_samples", p, 0, 0, 10000));
    spec.derivative = json_bool(s[i], "derivative", p, false);
    const std::string m = (spec.derivative ? "d" : "") + label;
    const auto twice = std::find(measured.begin(), measured.end(), m);
    if (twice != measured.end()) {
      json_error(p, "measures \"" + m + "\" again (as " + path + "[" + std::to_string(twice - measured.begin()) +
                        "] does): a measurement label must be unique");
    }
    measured.push_back(m);
    out.push_back(spec);
  }
  return out;
}

std::vector<std::string> plants_from_json(const nlohmann::json& c, const std::string& path,
                                          const std::vector<std::string>& kinds) {
  if (!c.contains("plants")) return {kinds.front()};
  std::string list, either;
  for (std::size_t i = 0; i < kinds.size(); ++i) {
    list += (i ? ", \"" : "\"") + kinds[i] + "\"";
    either += (i == 0 ? "\"" : i + 1 == kinds.size() ? " or \"" : ", \"") + kinds[i] + "\"";
  }
  const nlohmann::json& pl = c["plants"];
  if (!pl.is_array() || pl.empty()) json_error(path, "expected [" + list + "] or a subset");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < pl.size(); ++i) {
    if (!pl[i].is_string() || std::find(kinds.begin(), kinds.end(), pl[i].get<std::string>()) == kinds.end()) {
      json_error(path + "[" + std::to_string(i) + "]", "expected " + either);
    }
    if (std::find(out.begin(), out.end(), pl[i].get<std::string>()) != out.end()) {
      json_error(path + "[" + std::to_string(i) + "]", "\"" + pl[i].get<std::string>() + "\" is listed twice");
    }
    out.push_back(pl[i].get<std::string>());
  }
  return out;
}

std::string experiment_name(const nlohmann::json& c, const std::string& path) {
  const std::string name = json_string(c, "name", path);
  if (!file_name_safe(name)) json_error(path + ".name", "1 … 64 letters, digits, '_', '-', '+' or '.' (it names files)");
  return name;
}

const nlohmann::json& variants_array(const nlohmann::json& c, const std::string& path) {
  const nlohmann::json& vs = json_require(c, "variants", path);
  if (!vs.is_array() || vs.empty()) json_error(path + ".variants", "expected a non-empty array");
  if (vs.size() > kMaxVariants) {
    json_error(path + ".variants", "at most " + std::to_string(kMaxVariants) + " variants, got " + std::to_string(vs.size()));
  }
  return vs;
}

std::string variant_label(const nlohmann::json& v, const std::string& vp, const std::vector<std::string>& earlier) {
  const std::string label = json_string(v, "label", vp);
  if (!file_name_safe(label)) json_error(vp + ".label", "1 … 64 letters, digits, '_', '-', '+' or '.' (it names files)");
  if (std::find(earlier.begin(), earlier.end(), label) != earlier.end()) {
    json_error(vp + ".label", "\"" + label + "\" labels another variant too");
  }
  return label;
}

std::string run_label(const std::string& variant, const std::string& plant_kind) {
  return variant.empty() ? plant_kind : variant + "_" + plant_kind;
}

std::vector<std::string> experiment_plants(const nlohmann::json& c, const std::string& path) {
  const bool cable = c.is_object() && c.contains("robot");
  return plants_from_json(c, path + ".plants", cable ? std::vector<std::string>{"rigid", "elastic"}
                                                     : std::vector<std::string>{"nonlinear", "linear"});
}

std::vector<std::string> experiment_run_labels(const nlohmann::json& c, const std::string& path) {
  std::vector<std::string> variants;
  if (!c.contains("variants")) {
    variants.push_back("");
  } else {
    const nlohmann::json& vs = variants_array(c, path);
    for (std::size_t i = 0; i < vs.size(); ++i)
      variants.push_back(variant_label(vs[i], path + ".variants[" + std::to_string(i) + "]", variants));
  }
  std::vector<std::string> out;
  for (const std::string& v : variants)
    for (const std::string& kind : experiment_plants(c, path)) out.push_back(run_label(v, kind));
  return out;
}

nlohmann::json variant_controller(const nlohmann::json& base, const nlohmann::json& variant) {
  nlohmann::json c = base;
  if (!variant.contains("controller")) return c;
  const nlohmann::json& vc = variant["controller"];
  if (vc.is_object() && vc.contains("type") && vc["type"] != base.value("type", nlohmann::json())) return vc;
  c.merge_patch(vc);
  return c;
}

}  // namespace flexlab
