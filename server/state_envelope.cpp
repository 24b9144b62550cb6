#include "server/state_envelope.h"

#include <cmath>
#include <cstdio>

namespace flexlab {

StateEnvelope::StateEnvelope(const std::vector<std::string>& state_labels, EnvelopeLimits limits)
    : lim_(limits), labels_(state_labels.begin() + static_cast<std::ptrdiff_t>(state_labels.size() / 2), state_labels.end()) {
  for (std::size_t i = 0; i < labels_.size(); ++i) {
    const std::string& l = labels_[i];
    if (l.size() > 1 && l[0] == 'u' && l.find_first_not_of("0123456789", 1) == std::string::npos) {
      elastic_.push_back(static_cast<int>(i));
      translation_.push_back(static_cast<char>((std::stoi(l.substr(1)) - 1) % 6 < 3));
    } else {
      joints_.push_back(static_cast<int>(i));
    }
  }
}

void StateEnvelope::on_sample(double t, const double* x, std::size_t n, const double* ref, std::size_t refs) {
  if (out() || n != 2 * labels_.size()) return;
  const double* pos = x + labels_.size();  // [u, q]
  char buf[160];
  for (std::size_t k = 0; k < elastic_.size(); ++k) {
    const double v = std::abs(pos[elastic_[k]]);
    const double limit = translation_[k] ? lim_.translation_limit : lim_.rotation_limit;
    if (!(v <= limit)) {  // NaN too
      std::snprintf(buf, sizeof buf, "%s is %.3g %s (beyond %.3g %s: a bar this bent has failed)",
                    labels_[static_cast<std::size_t>(elastic_[k])].c_str(), translation_[k] ? v * 1e3 : v,
                    translation_[k] ? "mm" : "rad", translation_[k] ? limit * 1e3 : limit, translation_[k] ? "mm" : "rad");
      what_ = buf;
      t_out_ = t;
      out_.store(true, std::memory_order_release);
      return;
    }
  }
  double worst = 0;
  std::size_t worst_j = 0;
  for (std::size_t j = 0; j < joints_.size() && j < refs; ++j) {
    const double d = std::abs(pos[joints_[j]] - ref[j]);
    if (!(d <= worst)) {
      worst = d;
      worst_j = j;
    }
  }
  if (!(worst > lim_.angle_limit)) {
    away_since_ = -1;
    return;
  }
  if (away_since_ < 0) away_since_ = t;
  if (t - away_since_ < lim_.hold_seconds) return;
  std::snprintf(buf, sizeof buf, "%s is %.1f° from its reference for %.1f s (more than %.0f°)",
                labels_[static_cast<std::size_t>(joints_[worst_j])].c_str(), worst * 180 / 3.14159265358979323846,
                t - away_since_, lim_.angle_limit * 180 / 3.14159265358979323846);
  what_ = buf;
  t_out_ = t;
  out_.store(true, std::memory_order_release);
}

nlohmann::json StateEnvelope::status() const {
  if (!out()) return nullptr;
  return {{"what", what_}, {"t", t_out_}};
}

}  // namespace flexlab
