// StateEnvelope: whether a live mechanism session's state is still sane — the arm near
// its reference and the structure not bent beyond what a steel bar survives — so the
// dashboard can say "this run has gone wrong, reset it" instead of "running" while the
// arm swings between 142° and 174°. Fed every control period (on the Loop's thread,
// allocation-free) with the state x = [u̇, q̇, u, q] and the reference of each joint;
// read from any thread.
//   out of the envelope when, for hold_seconds (2 s) without a break, some joint is more
//   than angle_limit (30°) from its reference; or at once when an elastic translation
//   exceeds 25 mm or an elastic rotation 0.1 rad (0.5 m steel bars yield long before).
// It stays out (latched, with what and when) until the run is replaced (a reset).
// Units: SI, angles [rad], t [s].
#pragma once

#include <atomic>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace flexlab {

struct EnvelopeLimits {
  double angle_limit = 30.0 * 3.14159265358979323846 / 180.0;  // [rad] |q − r| per joint
  double hold_seconds = 2.0;                                    // [s] that long, without a break
  double translation_limit = 0.025;                             // [m] |u| of a translation DOF
  double rotation_limit = 0.1;                                  // [rad] |u| of a rotation DOF
};

class StateEnvelope {
 public:
  /// state_labels: the mechanism's (Mechanism::state_labels: du7 … dq, u7 … u30, q); the
  /// second half are the coordinates: "u<k>" elastic (k−1 mod 6 < 3 a translation), the
  /// others the joints, in order.
  explicit StateEnvelope(const std::vector<std::string>& state_labels, EnvelopeLimits limits = {});

  /// One period: t [s], x the state (2n: [u̇, q̇, u, q]), ref the joints' references
  /// (ref[j], j < joints; fewer: those only). Ignored once out.
  void on_sample(double t, const double* x, std::size_t n, const double* ref, std::size_t refs);

  bool out() const { return out_.load(std::memory_order_acquire); }
  /// null while inside; else {"what": "q is 34.2° from its reference for 2.0 s", "t": time out [s]}.
  nlohmann::json status() const;

 private:
  EnvelopeLimits lim_;
  std::vector<int> elastic_;       // state index (in u) of each elastic DOF
  std::vector<char> translation_;  // per elastic DOF
  std::vector<int> joints_;        // index (in u, q) of each joint
  std::vector<std::string> labels_;  // the coordinates' (the second half of the state labels)
  double away_since_ = -1;  // t when some joint first left angle_limit (−1: inside)
  std::atomic<bool> out_{false};
  // Written once before out_ is set (release), read after it (acquire).
  std::string what_;
  double t_out_ = 0;
};

}  // namespace flexlab
