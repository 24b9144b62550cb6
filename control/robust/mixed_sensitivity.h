// Mixed-sensitivity H∞ design (thesis § 5.4.1, eqs. 5-15 … 5-19, Fig. 5.10).
//
// For a plant G (continuous, p outputs y, m inputs u) and weights Ws (p×p), WT (p×p),
// Wu (m×m), the generalized plant P takes [r; u] (r: p references) to
//   z1 = Ws e,   z2 = WT G u,   z3 = Wu u,   and the measurement e = r − G u.
// A controller u = K e (negative feedback on y) closes it to
//   F_l(P, K) = [Ws S; WT T; Wu K S],   S = (I + G K)⁻¹,  T = G K S,
// and hinf_synthesis (control/robust/hinf_synthesis.h) minimizes γ > ‖F_l(P, K)‖∞,
// which bounds each of |Ws S|, |WT T|, |Wu K S| by γ at every frequency (eqs. 5-17 …
// 5-19). P's state is [x_G, x_Ws, x_WT, x_Wu]. Requirements come from SB10AD: Wu needs
// a feedthrough (D12 = [−Ws_D G_D; WT_D G_D; Wu_D] full column rank) and G must have no poles on
// the imaginary axis (a pure integrator needs a small shift). Units: those of G; the
// weights make z dimensionless.
#pragma once

#include "control/robust/hinf_synthesis.h"
#include "control/state_space.h"

namespace flexlab {

struct MixedSensitivityWeights {
  StateSpace Ws;  // on the error e (p×p)
  StateSpace WT;  // on the output G u (p×p)
  StateSpace Wu;  // on the control u (m×m)
};

/// The generalized plant P (inputs [r; u], outputs [z1; z2; z3; e]); throws
/// std::invalid_argument naming G or the weight whose size or time base does not fit.
StateSpace mixed_sensitivity_plant(const StateSpace& G, const MixedSensitivityWeights& w);

struct MixedSensitivity {
  StateSpace plant;          // P
  HinfSynthesis synthesis;   // K (u = K e), F_l(P, K) and γ
};

/// P, then hinf_synthesis(P, p measurements, m controls, options). Throws as both.
MixedSensitivity mixed_sensitivity(const StateSpace& G, const MixedSensitivityWeights& w,
                                   const HinfOptions& options = {});

}  // namespace flexlab
