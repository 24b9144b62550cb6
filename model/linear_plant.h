// LinearPlant: the linearized mechanism (linearize.h) behind the Plant
// contract, integrated exactly under zero-order hold: over a step h,
// Δx⁺ = Φ Δx + Γ Δv with [Φ Γ; 0 I] = exp([F G; 0 0] h). It reports the
// absolute state x = x_e + Δx and takes absolute inputs: joint torques [N·m]
// and an optional force on the tip node [N] (the model's only load input).
// Φ and Γ are kept for the last h: a step of the same h up to the rounding of the
// times that give it (t_{k+1} − t_k at t = 100 s is off by ~1e-14 s) reuses them.
#pragma once

#include "model/linearize.h"
#include "model/plant.h"

namespace flexlab {

class LinearPlant : public Plant {
 public:
  /// tip_node: 1-based node number of the model's tip-force input.
  LinearPlant(LinearModel model, int tip_node);
  int num_states() const override { return static_cast<int>(model_.F.rows()); }
  int num_actuators() const override { return num_joints_; }
  std::vector<std::string> state_labels() const override { return model_.state_labels; }
  void reset(double t0, const Eigen::VectorXd& x0) override;
  void set_input(const Eigen::VectorXd& torque, const std::vector<NodalLoad>& loads) override;
  void advance_to(double t) override;
  double time() const override { return t_; }
  const Eigen::VectorXd& state() const override { return x_; }
  const LinearModel& model() const { return model_; }
  /// How many times Φ and Γ were computed (a matrix exponential each).
  long discretizations() const { return discretizations_; }

 private:
  void discretize(double h);
  LinearModel model_;
  int num_joints_;
  int tip_node_;
  double t_ = 0;
  Eigen::VectorXd x_, dx_, dv_;
  double h_cached_ = -1;
  long discretizations_ = 0;
  Eigen::MatrixXd Phi_, Gamma_;
};

}  // namespace flexlab
