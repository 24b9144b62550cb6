#include "hardware/experiment/design_context.h"

namespace flexlab {

int measurement_of(const DesignContext& ctx, int state) {
  int where = -1;
  for (std::size_t i = 0; i < ctx.measured_states.size(); ++i)
    if (ctx.measured_states[i] == state) where = static_cast<int>(i);
  return where;
}

}  // namespace flexlab
