#include "model/json_fields.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "model/field_error.h"

namespace flexlab {

void json_error(const std::string& path, const std::string& what) { throw FieldError(path, what); }

const nlohmann::json& json_require(const nlohmann::json& j, const std::string& key,
                                   const std::string& path) {
  if (!j.is_object()) json_error(path, "expected an object");
  auto it = j.find(key);
  if (it == j.end()) json_error(path + "." + key, "missing");
  return *it;
}

void json_check_keys(const nlohmann::json& j, const std::string& path, std::initializer_list<const char*> allowed,
                     const std::string& what) {
  if (!j.is_object()) json_error(path, std::string("must be an object, got ") + j.type_name());
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool ok = false;
    for (const char* a : allowed) ok = ok || it.key() == a;
    if (!ok) {
      std::string list;
      for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
      json_error(path + "." + it.key(), "unknown field" + what + " (expected one of: " + list + ")");
    }
  }
}

const nlohmann::json* json_member(const nlohmann::json& j, const char* key) {
  auto it = j.find(key);
  return it == j.end() ? nullptr : &*it;
}

std::string json_number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

void json_check_finite(double v, const std::string& path) {
  if (!std::isfinite(v)) json_error(path, "must be finite, got " + json_number_text(v));
}

void json_check_positive(double v, const std::string& path) {
  json_check_finite(v, path);
  if (!(v > 0.0)) json_error(path, "must be > 0, got " + json_number_text(v));
}

void json_check_non_negative(double v, const std::string& path) {
  json_check_finite(v, path);
  if (v < 0.0) json_error(path, "must be >= 0, got " + json_number_text(v));
}

double json_to_number(const nlohmann::json& v, const std::string& path) {
  if (!v.is_number()) json_error(path, std::string("must be a number, got ") + v.type_name());
  const double d = v.get<double>();
  json_check_finite(d, path);
  return d;
}

double json_number_or(const nlohmann::json& j, const char* key, const std::string& path, double fallback) {
  const nlohmann::json* m = json_member(j, key);
  return m ? json_to_number(*m, path + "." + key) : fallback;
}

double json_number(const nlohmann::json& j, const std::string& key, const std::string& path,
                   double fallback, double min, double max) {
  const std::string p = path + "." + key;
  if (!j.is_object()) json_error(path, "expected an object");
  auto it = j.find(key);
  if (it == j.end()) {
    if (std::isnan(fallback)) json_error(p, "missing");
    return fallback;
  }
  if (!it->is_number()) json_error(p, "expected a number, got " + std::string(it->type_name()));
  const double v = it->get<double>();
  if (!std::isfinite(v)) json_error(p, "must be finite");
  if (v < min) json_error(p, "must be >= " + json_number_text(min) + ", got " + json_number_text(v));
  if (v > max) json_error(p, "must be <= " + json_number_text(max) + ", got " + json_number_text(v));
  return v;
}

long json_integer(const nlohmann::json& j, const std::string& key, const std::string& path,
                  long fallback, long min, long max) {
  const std::string p = path + "." + key;
  if (!j.is_object()) json_error(path, "expected an object");
  auto it = j.find(key);
  if (it == j.end()) {
    if (fallback < min) json_error(p, "missing");
    return fallback;
  }
  if (!it->is_number_integer()) json_error(p, "expected an integer");
  const long v = it->get<long>();
  if (v < min || v > max) {
    json_error(p, "must be in [" + std::to_string(min) + ", " + std::to_string(max) + "], got " +
                      json_number_text(v));
  }
  return v;
}

bool json_bool(const nlohmann::json& j, const std::string& key, const std::string& path, bool fallback) {
  if (!j.is_object()) json_error(path, "expected an object");
  auto it = j.find(key);
  if (it == j.end()) return fallback;
  if (!it->is_boolean()) json_error(path + "." + key, "expected true or false");
  return it->get<bool>();
}

std::string json_string(const nlohmann::json& j, const std::string& key, const std::string& path,
                        const std::string& fallback) {
  const std::string p = path + "." + key;
  if (!j.is_object()) json_error(path, "expected an object");
  auto it = j.find(key);
  if (it == j.end()) {
    if (fallback == "\x01required") json_error(p, "missing");
    return fallback;
  }
  if (!it->is_string()) json_error(p, "expected a string");
  return it->get<std::string>();
}

Eigen::Vector3d json_vector3(const nlohmann::json& j, const std::string& key,
                             const std::string& path) {
  const std::string p = path + "." + key;
  const nlohmann::json& a = json_require(j, key, path);
  if (!a.is_array() || a.size() != 3) json_error(p, "expected 3 numbers");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    if (!a[i].is_number() || !std::isfinite(a[i].get<double>())) {
      json_error(p, "expected 3 finite numbers");
    }
    v[i] = a[i].get<double>();
  }
  return v;
}

nlohmann::json json_load_file(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw std::invalid_argument(file + ": cannot open");
  try {
    return nlohmann::json::parse(in, nullptr, true, /*ignore_comments=*/true);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::invalid_argument(file + ": invalid JSON: " + e.what());
  }
}

}  // namespace flexlab
