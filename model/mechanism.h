// Mechanism: the plain-data description of a flexible multibody chain for the
// ERLS model — nodes, beam elements, rigid bodies (the ERLS links), revolute
// joints, removed DOFs — built from a JSON config (config/mechanisms/*.json).
//
// Geometry is given at the reference configuration q = 0 (every joint angle
// zero), in the global frame [m]. Node n (1-based) carries global DOFs
// 6(n−1) … 6(n−1)+5 = (x, y, z, θx, θy, θz), labelled u1 … u6N as in the
// thesis. Nodes on `fixed_points` lose all six elastic DOFs (at a hub, q
// carries the motion); the rest are the free elastic DOFs u, in label order.
// Each element belongs to one body; a body moves rigidly (ERLS) with the
// chain of joints from the ground to it.
#pragma once

#include <Eigen/Dense>
#include <map>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "model/beam_element.h"
#include "model/section.h"

namespace flexlab {

struct MechanismElement {
  int node[2] = {0, 0};     // 0-based node indices
  int body = 0;             // owning body
  Eigen::Matrix3d R0;       // element frame (columns x, y, z) at q = 0
  BeamElementMatrices mat;  // local volume integrals
  Section section;          // for point-wise evaluations (energy, drawing)
  double rho = 0;           // density [kg/m³]
};

struct MechanismJoint {
  std::string name;
  int parent_body = -1;     // -1: ground
  int child_body = 0;
  Eigen::Vector3d axis0;    // unit axis at q = 0 (global)
  Eigen::Vector3d point0;   // a point on the axis at q = 0 [m]
  double rotor_inertia = 0; // motor rotor inertia on this joint [kg·m²]
};

struct MechanismBody {
  std::string name;
  std::vector<int> chain;   // joint indices from the ground to this body
};

struct LumpedMass {
  int node = 0;
  int body = 0;
  double mass = 0;                             // [kg]
  Eigen::Vector3d inertia = Eigen::Vector3d::Zero();  // about global axes [kg·m²]
};

struct Mechanism {
  std::string name;
  std::vector<Eigen::Vector3d> node_position0;  // [m] at q = 0
  std::vector<int> node_body;                   // body that carries loads on the node
  std::map<std::string, int> point_node;        // named points → node index
  std::vector<MechanismElement> elements;
  std::vector<MechanismBody> bodies;            // parents precede children
  std::vector<MechanismJoint> joints;           // parents precede children
  std::vector<LumpedMass> lumped;
  std::vector<int> dof_to_free;  // global DOF → free elastic index, or −1 if removed
  std::vector<int> free_to_dof;  // free elastic index → global DOF
  double alpha = 0;              // Rayleigh mass coefficient [1/s]
  double beta = 0;               // Rayleigh stiffness coefficient [s]
  Eigen::Vector3d gravity = Eigen::Vector3d(0, -9.81, 0);  // [m/s²]
  int tip_node = -1;             // node of the point named "tip" (−1 if none)

  int num_nodes() const { return static_cast<int>(node_position0.size()); }
  int num_free() const { return static_cast<int>(free_to_dof.size()); }
  int num_joints() const { return static_cast<int>(joints.size()); }
  /// Number of generalized coordinates of the coupled model: free u plus q.
  int num_coords() const { return num_free() + num_joints(); }
  /// "u19" for the free DOF whose global number is 19.
  std::string free_label(int free_index) const;
  /// State labels in the order [u̇…, q̇…, u…, q…] ("du19", "dq", "u19", "q").
  std::vector<std::string> state_labels() const;
  /// The units of state_labels(): a free DOF is a translation "m" or a rotation "rad"
  /// by its place in its node's six (x, y, z, θx, θy, θz), a joint angle "rad", and
  /// their rates "m/s", "rad/s".
  std::vector<std::string> state_units() const;
  /// Index of a state label, or −1.
  int state_index(const std::string& label) const;
  /// state_index(label), or a FieldError at `path`: unknown state "x" (use …) with
  /// state_label_hint(); the label echoed to at most 64 characters (it may be a client's).
  int require_state_index(const std::string& label, const std::string& path) const;
  /// The state labels in brief, from this mechanism's own: "u7 … u30, q, du7 … du30, dq"
  /// for the L-shape (every joint named, the elastic DOFs as first … last).
  std::string state_label_hint() const;
};

/// The finest mesh an override may ask for: 16 elements per beam make the L-shape 386
/// states, whose LQR design takes about 3.4 s here (a cost cap of the server's).
inline constexpr int kMaxElementsPerBeam = 16;

/// Physical-parameter overrides applied while building (plant mismatch, sweeps).
struct MechanismOverrides {
  double E_scale = 1.0;
  double rho_scale = 1.0;
  double length_scale = 1.0;
  int elements_per_beam = 0;      // 0: as in the config; at most kMaxElementsPerBeam
  bool zero_gravity = false;
  bool zero_damping = false;
  double damping_scale = 1.0;     // factor on the Rayleigh α and β (0 … 1e3)
  double rayleigh_alpha = -1;     // ≥ 0: α [1/s] in place of the file's (0 … 1e3), before damping_scale
  double rayleigh_beta = -1;      // ≥ 0: β [s] in place of the file's (0 … 1e-3); −1 (JSON null): the file's
  bool operator==(const MechanismOverrides&) const = default;
};

/// Builds a mechanism from its JSON description. Throws std::invalid_argument
/// with the path of the offending field ("mechanism.joints[0].axis: …").
Mechanism mechanism_from_json(const nlohmann::json& config, const MechanismOverrides& o = {});
/// The mechanism file at path (its "extends" resolved: model/config_files.h).
Mechanism load_mechanism(const std::string& path, const MechanismOverrides& o = {});

/// Reads the overrides object c[key] (absent: `base` unchanged) on top of `base`:
///   { "E_scale", "rho_scale", "length_scale", "elements_per_beam", "zero_gravity", "zero_damping",
///     "damping_scale", "rayleigh_alpha", "rayleigh_beta" (null: the file's) }
/// Unknown keys and out-of-range values throw std::invalid_argument naming
/// "<path>.<key>.<field>".
MechanismOverrides mechanism_overrides_from_json(const nlohmann::json& c, const std::string& key,
                                                 const std::string& path, MechanismOverrides base = {});
/// All seven fields, as mechanism_overrides_from_json reads them.
nlohmann::json mechanism_overrides_to_json(const MechanismOverrides& o);

}  // namespace flexlab
