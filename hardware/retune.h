// Live retuning: change a running Loop's controller from a JSON patch.
//
// The patch is merged (RFC 7396 merge patch; a different "type" replaces the spec)
// into the current spec, the controller is designed here — on the caller's thread,
// off the control path (an LQR redesign of the 50-state model takes milliseconds) —
// and handed to Loop::replace_controller(), which switches at the next period with
// a bumpless blend. If the design fails (R ≤ 0, NaN, Hc > Hp, a horizon beyond the
// limits, a gain that does not stabilize) nothing changes: the spec stays as it
// was, the Loop keeps running the old controller, and the result names the field.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "hardware/controller_design.h"
#include "hardware/loop.h"

namespace flexlab {

struct RetuneResult {
  bool ok = false;
  std::string error;  // "controller.R: must be > 0" when !ok
};

/// spec: the running controller's spec, updated only on success.
RetuneResult retune(Loop& loop, nlohmann::json& spec, const nlohmann::json& patch,
                    const DesignContext& ctx, const std::string& path = "controller");

}  // namespace flexlab
