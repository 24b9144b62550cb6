// PlantGeometry: the mechanism a simulated plant really has — its node positions
// for drawing the plant and for locating a spring pull — which differs from the
// controller's design model when a plant override changes a length. A live plant
// change swaps it (same mesh, so node numbers and workspaces stay valid).
// Thread-safe: readers take a shared_ptr copy under a short mutex and keep it for
// as long as they use it.
#pragma once

#include <memory>
#include <mutex>
#include <utility>

#include "model/mechanism.h"

namespace flexlab {

class PlantGeometry {
 public:
  explicit PlantGeometry(std::shared_ptr<const Mechanism> m) : m_(std::move(m)) {}

  std::shared_ptr<const Mechanism> get() const {
    std::lock_guard<std::mutex> lock(mu_);
    return m_;
  }
  void set(std::shared_ptr<const Mechanism> m) {
    std::lock_guard<std::mutex> lock(mu_);
    m_ = std::move(m);
  }

 private:
  mutable std::mutex mu_;
  std::shared_ptr<const Mechanism> m_;
};

}  // namespace flexlab
