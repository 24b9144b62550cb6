// FieldError: a bad value in something a user gave (a config file, a request body, a
// session command), with the field named by its JSON path ("experiment.controller.R",
// "patch.Q.q", "body.preset") and what is wrong with it ("must be > 0, got -1"), so a
// reply can carry both without parsing a message. what() is "field: detail", so code
// that catches std::invalid_argument still reports one line. Thrown where JSON is read
// (json_error, model/json_fields.h); a reader of a part under its own path rethrows
// with prefixed(); a boundary that answers a client takes any exception apart with
// as_field_error().
#pragma once

#include <exception>
#include <stdexcept>
#include <string>

namespace flexlab {

struct FieldError : std::invalid_argument {
  /// A field read from the root may start with its separator (".overrides.E_scale"):
  /// it is dropped ("overrides.E_scale").
  FieldError(std::string field, std::string detail);
  std::string field;   // the JSON path; "" when the error is about the whole input
  std::string detail;  // what is wrong, without the field
};

/// e under `prefix`: the field "R" under "patch" is "patch.R"; one that starts with "["
/// is appended as it is ("filters" + "[2]"); an empty field becomes the prefix.
FieldError prefixed(const FieldError& e, const std::string& prefix);

/// The field and detail of an exception from reading input: a FieldError's own; any
/// other std::exception whose message is "<path>: <detail>" with a one-word path (no
/// space; the older style of validate() functions) split there; otherwise
/// {fallback_field, what()}.
FieldError as_field_error(const std::exception& e, const std::string& fallback_field);

}  // namespace flexlab
