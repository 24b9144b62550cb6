#include "model/field_error.h"

#include <utility>

namespace flexlab {

namespace {
// A path read from the root starts with its separator (".overrides.E_scale"): drop it.
std::string from_root(std::string f) {
  if (!f.empty() && f[0] == '.') f.erase(0, 1);
  return f;
}
}  // namespace

FieldError::FieldError(std::string f, std::string d)
    : std::invalid_argument(from_root(f).empty() ? d : from_root(f) + ": " + d), field(from_root(std::move(f))), detail(std::move(d)) {}

FieldError prefixed(const FieldError& e, const std::string& prefix) {
  if (prefix.empty()) return e;
  if (e.field.empty()) return FieldError(prefix, e.detail);
  return FieldError(prefix + (e.field[0] == '[' ? "" : ".") + e.field, e.detail);
}

FieldError as_field_error(const std::exception& e, const std::string& fallback_field) {
  if (const auto* f = dynamic_cast<const FieldError*>(&e)) return *f;
  const std::string msg = e.what();
  const auto colon = msg.find(": ");
  if (colon != std::string::npos && colon > 0 && msg.find(' ') > colon) {
    return FieldError(msg.substr(0, colon), msg.substr(colon + 2));
  }
  return FieldError(fallback_field, msg);
}

}  // namespace flexlab
