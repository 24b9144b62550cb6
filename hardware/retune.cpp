#include "hardware/retune.h"

#include <stdexcept>

namespace flexlab {

RetuneResult retune(Loop& loop, nlohmann::json& spec, const nlohmann::json& patch,
                    const DesignContext& ctx, const std::string& path) {
  RetuneResult r;
  if (!patch.is_object()) {
    r.error = path + ": expected an object of parameters";
    return r;
  }
  nlohmann::json next = spec;
  if (patch.contains("type") && patch["type"] != spec.value("type", nlohmann::json())) {
    next = patch;
  } else {
    next.merge_patch(patch);
  }
  try {
    loop.replace_controller(design_controller(next, ctx, path));
  } catch (const std::exception& e) {
    r.error = e.what();
    return r;
  }
  spec = std::move(next);
  r.ok = true;
  return r;
}

}  // namespace flexlab
