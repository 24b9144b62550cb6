// FieldError: the field an error names travels as a field, not inside a message to be
// parsed back: json_error throws it, prefixed() puts a reader's path before it, and
// as_field_error() takes any exception from reading input apart (older
// "field: detail" messages of validate() functions too).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "model/field_error.h"
#include "model/json_fields.h"
#include "model/mechanism.h"
#include "test_support.h"

using namespace flexlab;

TEST(FieldError, JsonReadersThrowItWithTheFieldAndTheDetailApart) {
  const nlohmann::json j = {{"R", -1.0}};
  try {
    json_number(j, "R", "spec", 1.0, 1e-12);
    FAIL() << "no throw";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field, "spec.R");
    EXPECT_EQ(std::string(e.what()), e.field + ": " + e.detail);
    EXPECT_NE(e.detail.find("-1"), std::string::npos) << e.detail;
  }
  // A path read from the root (".overrides.E_scale") is named without its leading dot.
  EXPECT_EQ(FieldError(".overrides.E_scale", "must be > 0").field, "overrides.E_scale");
}

TEST(FieldError, PrefixedPutsTheReadersPathFirst) {
  EXPECT_EQ(prefixed(FieldError("R", "must be > 0"), "patch").field, "patch.R");
  EXPECT_EQ(prefixed(FieldError("[2].omega", "too high"), "filters").field, "filters[2].omega");
  EXPECT_EQ(prefixed(FieldError("", "not an object"), "spec").field, "spec");
  EXPECT_EQ(std::string(prefixed(FieldError("R", "must be > 0"), "patch").what()), "patch.R: must be > 0");
  EXPECT_EQ(prefixed(FieldError("R", "x"), "").field, "R");
}

TEST(FieldError, AsFieldErrorReadsTypedAndOlderErrors) {
  EXPECT_EQ(as_field_error(FieldError("spec.Q.q", "must be >= 0"), "spec").field, "spec.Q.q");
  const FieldError old = as_field_error(std::invalid_argument("pid.kp: must be finite, is nan"), "spec");
  EXPECT_EQ(old.field, "pid.kp");
  EXPECT_EQ(old.detail, "must be finite, is nan");
  // A sentence with a colon is not a field.
  EXPECT_EQ(as_field_error(std::invalid_argument("the plant has no linear form: constraints"), "controller").field, "controller");
  EXPECT_EQ(as_field_error(std::runtime_error("no colon here"), "body").field, "body");
  EXPECT_EQ(as_field_error(std::runtime_error("no colon here"), "body").detail, "no colon here");
}

TEST(FieldError, AnUnknownStateIsNamedWithTheMechanismsOwnLabels) {
  const Mechanism lshape = test::load("lshape"), two = test::load("two_link");
  EXPECT_EQ(lshape.state_label_hint(), "u7 … u30, q, du7 … du30, dq");
  const std::vector<std::string> labels = two.state_labels();
  const std::string hint = two.state_label_hint();
  // The two-link arm's joints and its first and last elastic DOF, not the L-shape's.
  for (const auto& j : two.joints) EXPECT_NE(hint.find(j.name), std::string::npos) << hint;
  EXPECT_NE(hint.find(two.free_label(two.num_free() - 1)), std::string::npos) << hint;
  try {
    two.require_state_index("qq", "spec.outputs[1]");
    FAIL() << "no throw";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field, "spec.outputs[1]");
    EXPECT_EQ(e.detail, "unknown state \"qq\" (use " + hint + ")");
  }
  EXPECT_EQ(two.require_state_index(labels.back(), "x"), static_cast<int>(labels.size()) - 1);
}
