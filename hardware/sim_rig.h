// SimRig: a Rig made of a simulated Plant plus sensor and actuator models.
//
// Sensors measure chosen plant states. Each sensor sample, in this order:
//   value = x[state_index]            (true state, SI units of the state label)
//         + N(0, noise_std²)          (additive Gaussian noise, seeded: deterministic)
//   value = quantum · round(value / quantum)   (quantisation, e.g. encoder counts)
//   returned d = delay_samples reads later     (pure delay; the Loop reads once
//                                               per control period, so d periods)
// Until d samples have been taken a delayed sensor returns its first sample.
// Measurement.t is the time of the read (a delayed value is d reads older).
// Actuators: optional symmetric saturation |τ_i| <= torque_limit_i [N·m], and an
// optional delay of d writes (actuator_delay_samples): the torque written at t_k
// acts from t_{k+d}, as on a real rig, where the command computed from the sensors
// of period k reaches the drive in period k + 1 (the first write fills the line).
// read()/write()/advance_to() forward to the plant; its errors propagate
// (std::invalid_argument from set_input, DivergenceError from advance_to).
// read() and write() allocate nothing once their buffers are sized (the first
// reads and writes; a sensor delay line grows over its first d reads); what the
// plant's set_input() and advance_to() do is the plant's.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "hardware/rig.h"
#include "model/plant.h"

namespace flexlab {

/// How one sensor corrupts the true value. Ideal by default.
struct SensorModel {
  double noise_std = 0.0;  // standard deviation of additive Gaussian noise (>= 0)
  double quantum = 0.0;    // quantisation step (> 0), 0 = none
  int delay_samples = 0;   // pure delay in samples (>= 0)
};

/// One sensor: which plant state it measures, and how.
struct SensorSpec {
  int state_index = 0;  // 0-based index into plant->state()
  SensorModel model{};
  std::string label{};  // measurement label; empty = plant->state_labels()[state_index]
                        // ("d" + it for a derivative sensor: "ddq")
  bool derivative = false;  // senses the rate of x[state_index] (on "dq": a joint accelerometer
                            // [rad/s²]) as its mean over the last period, (x_k − x_{k−1})/(t_k − t_{k−1}):
                            // an ADC that averages over its sample period. A point sample of ẋ
                            // would alias the fast modes each torque step excites into a bias.
                            // 0 at the first read.
};

struct SimRigConfig {
  /// The sensors, in measurement order. Empty = every state, ideal.
  std::vector<SensorSpec> sensors{};
  /// Per-actuator saturation [N·m] (> 0; +inf = none). Empty = no saturation.
  Eigen::VectorXd torque_limit{};
  /// Seed of the noise generator (std::mt19937_64).
  std::uint64_t seed = 0;
  /// Writes between a command and its action (>= 0; 0: at once).
  int actuator_delay_samples = 0;
};

class SimRig : public Rig {
 public:
  /// Full-state, ideal sensors, no saturation.
  explicit SimRig(std::shared_ptr<Plant> plant);
  /// Throws std::invalid_argument naming the field ("sim_rig.sensors[1].quantum: ...").
  SimRig(std::shared_ptr<Plant> plant, SimRigConfig config);

  std::vector<std::string> measurement_labels() const override { return labels_; }
  int num_actuators() const override { return plant_->num_actuators(); }
  double time() const override { return plant_->time(); }
  const Measurement& read() override;
  /// Saturates, delays (actuator_delay_samples), then holds the torque and loads on the plant.
  void write(const Eigen::VectorXd& actuator_torque,
             const std::vector<NodalLoad>& loads) override;
  void advance_to(double t) override { plant_->advance_to(t); }
  const Eigen::VectorXd& applied_torque() const override { return applied_; }
  const Eigen::VectorXd& true_state() const override { return plant_->state(); }
  std::vector<std::string> true_state_labels() const override {
    return plant_->state_labels();
  }

  /// Resets the plant, the delay lines, the applied torque and the noise generator.
  void reset(double t0, const Eigen::VectorXd& x0);
  /// Swaps in another plant (changed parameters, same state labels) that goes on
  /// from the current time and state, with the torque applied now; sensors and
  /// their delay lines stay. Throws std::invalid_argument if the labels differ.
  void replace_plant(std::shared_ptr<Plant> plant);

  const SimRigConfig& config() const { return config_; }
  Plant& plant() { return *plant_; }
  const Plant& plant() const { return *plant_; }

 private:
  void clear_sensor_state();

  std::shared_ptr<Plant> plant_;
  SimRigConfig config_;
  std::vector<std::string> labels_;
  /// One sensor's last d + 1 samples: filled in order, then a ring (oldest at `oldest`).
  struct DelayLine {
    std::vector<double> samples;
    std::size_t oldest = 0;
  };

  std::mt19937_64 rng_;
  std::vector<DelayLine> delay_lines_;  // per sensor
  Measurement sample_;                  // read()'s
  // Written, not yet acting: m × d, column (command_head_ + j) % d the j-th oldest;
  // filled with the first command written (command_line_full_).
  Eigen::MatrixXd command_line_;
  int command_head_ = 0;
  bool command_line_full_ = false;
  Eigen::VectorXd tau_, acting_;  // write()'s work space
  Eigen::VectorXd applied_;
  Eigen::VectorXd prev_x_;       // the state at the last read (for rate sensors); empty before it
  double prev_t_ = 0;
};

}  // namespace flexlab
