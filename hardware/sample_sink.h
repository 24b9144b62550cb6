// SampleSink: who else sees every control-period sample of a Loop as it is made
// (the live server's telemetry ring). Called on the Loop's stepping thread right
// after the period is recorded, so it must be quick and must not block.
#pragma once

#include <Eigen/Dense>
#include <cstddef>

namespace flexlab {

class SampleSink {
 public:
  virtual ~SampleSink() = default;
  /// row: the period's values in the Loop's recorder column order
  /// (Loop::recorder().column_names(), n of them); true_state: the rig's true
  /// state at the start of the period, or where the rig does not know it (a real
  /// rig) the controller's state estimate (possibly augmented; empty if none).
  virtual void on_sample(const double* row, std::size_t n, const Eigen::VectorXd& true_state) = 0;
};

}  // namespace flexlab
