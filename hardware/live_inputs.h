// LiveInputs: what a person changes while a Loop runs — a set-point override,
// force pulses on nodes, and a spring pull of a node towards a point (the
// dashboard's mouse drag, MuJoCo-style). Any thread hands them in; the Loop
// takes them at the start of its next period, so a pulse starts on a period
// boundary and lasts ⌈duration/Ts⌉ periods. Thread-safe: the Loop's thread only
// ever takes a short mutex here.
//
// Reference: the override replaces the scenario's reference; a change with ramp
// T > 0 moves linearly from the reference in use when the Loop takes it to the
// new value over T seconds. Clearing it returns to the scenario's.
// Spring pull on node n towards p*: f = k (p* − p_n) − c ṗ_n, its magnitude
// clamped to max_spring_force [N]; p_n, ṗ_n from the true state through the
// node_motion function (hardware with no true state gets no spring).
// Units: t [s], forces [N], moments [N·m], positions [m], k [N/m], c [N·s/m].
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <mutex>
#include <optional>
#include <vector>

#include "model/plant.h"

namespace flexlab {

struct NodeMotion {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // [m], global
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // [m/s]
};
/// Node (1-based) motion from a plant state.
using NodeMotionFn = std::function<NodeMotion(int node, const Eigen::VectorXd& x)>;

/// Most force pulses active at once.
inline constexpr std::size_t kMaxLivePulses = 16;

class LiveInputs {
 public:
  explicit LiveInputs(NodeMotionFn node_motion = {}, double max_spring_force = 100.0);

  // ---- any thread ----
  /// value: the new reference (empty: back to the scenario's); ramp ≥ 0 [s].
  void set_reference(Eigen::VectorXd value, double ramp);
  /// A load held for `duration` [s] from the next period. Throws std::length_error
  /// when kMaxLivePulses are already active or waiting.
  void apply_force(NodalLoad load, double duration);
  /// Starts (or moves) the spring pull. Throws std::logic_error without node_motion.
  void spring_pull(int node, const Eigen::Vector3d& target, double stiffness, double damping);
  void release();
  /// Everything off: override, pulses, spring.
  void clear();

  // ---- the Loop's thread ----
  /// The reference at t given the scenario's.
  Eigen::VectorXd reference(double t, const Eigen::VectorXd& scenario_reference);
  /// The same into `out` (not scenario_reference itself): no heap allocation once
  /// out is sized, except the first period of a new override (it keeps where it starts).
  void reference(double t, const Eigen::VectorXd& scenario_reference, Eigen::VectorXd& out);
  /// Appends the live loads at t to `loads` (x: true state, may be empty) and
  /// writes [node, fx, fy, fz] of the total live force to `record` (node: the
  /// spring's, else the last pulse's, 0 if none). No heap allocation of its own once
  /// loads has room for kMaxLivePulses + 1 more (what node_motion does is its own).
  void add_loads(double t, const Eigen::VectorXd& x, std::vector<NodalLoad>& loads,
                 Eigen::VectorXd& record);

 private:
  struct Pulse {
    NodalLoad load;
    double duration = 0, t_end = 0;
    bool started = false;
  };
  struct Spring {
    int node = 0;
    Eigen::Vector3d target = Eigen::Vector3d::Zero();
    double k = 0, c = 0;
  };
  struct Ramp {
    Eigen::VectorXd from, to;
    double t0 = 0, T = 0;
    bool started = false;
  };

  NodeMotionFn node_motion_;
  double max_spring_force_;
  std::mutex mu_;
  std::optional<Ramp> override_;
  Eigen::VectorXd last_reference_;
  std::vector<Pulse> pulses_;
  std::optional<Spring> spring_;
};

}  // namespace flexlab
