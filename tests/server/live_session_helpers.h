// Helpers of the live-session tests: session options, run a command text on a
// session, find a telemetry column of its current run.
#pragma once

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "server/live_session.h"
#include "server/session_command.h"

namespace flexlab::session_test {

/// Options of a simulated session on the source tree's config/, at `speed`.
inline LiveSessionOptions options(double speed = 1.0) {
  LiveSessionOptions o;
  o.config_dir = FLEXLAB_CONFIG_DIR;
  o.speed = speed;
  return o;
}

/// Parses `text` with the session's limits and executes it; returns the ack's result.
inline nlohmann::json run(LiveSession& s, const std::string& text) {
  return s.execute(parse_session_command(std::string_view(text), s.limits()));
}

/// The index of column `name` in the current run's layout (a test failure if absent).
inline std::size_t column(const LiveSession& s, const std::string& name) {
  const nlohmann::json& cols = s.current()->layout["columns"];
  for (std::size_t i = 0; i < cols.size(); ++i) {
    if (cols[i] == name) return i;
  }
  ADD_FAILURE() << "no column " << name;
  return 0;
}

}  // namespace flexlab::session_test
