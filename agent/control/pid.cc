#include "agent/control/pid.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace kestrel::agent::control {

std::string ValidatePidGains(const PidGains& g, const std::string& where) {
  std::ostringstream out;
  auto finite_non_negative = [&](double v, const char* name) {
    if (!(std::isfinite(v) && v >= 0)) {
      out << where << "." << name << " = " << v << " must be finite and >= 0; ";
    }
  };
  finite_non_negative(g.kp, "kp");
  finite_non_negative(g.ki, "ki");
  finite_non_negative(g.kd, "kd");
  finite_non_negative(g.derivative_cutoff_hz, "derivative_cutoff_hz");
  // The limits may be infinite (no limit), not NaN.
  if (!(g.max_integral >= 0))
    out << where << ".max_integral = " << g.max_integral << " must be >= 0; ";
  if (!(g.max_output > 0)) out << where << ".max_output = " << g.max_output << " must be > 0; ";
  std::string s = out.str();
  if (!s.empty()) s.resize(s.size() - 2);
  return s;
}

Pid::Pid(const PidGains& gains) : gains_(gains) {
  const std::string error = ValidatePidGains(gains);
  if (!error.empty()) throw std::invalid_argument(error);
}

void Pid::Reset() {
  integral_ = 0;
  last_output_ = 0;
  derivative_filtered_ = 0;
  have_previous_ = false;
}

void Pid::set_integral(double value) {
  if (std::isfinite(value))
    integral_ = std::clamp(value, -gains_.max_integral, gains_.max_integral);
}

double Pid::Update(double setpoint, double measurement, double dt_s, double feed_forward) {
  if (!std::isfinite(setpoint) || !std::isfinite(measurement) || !std::isfinite(dt_s) ||
      !(dt_s > 0) || !std::isfinite(feed_forward)) {
    ++rejected_;
    return last_output_;
  }
  double derivative_term = 0;
  const bool first = !have_previous_;
  if (!first) derivative_term = -gains_.kd * (measurement - previous_measurement_) / dt_s;
  previous_measurement_ = measurement;
  have_previous_ = true;
  if (first) {
    // No history yet: no derivative, and the filter starts from the next real one.
    return Compute(setpoint - measurement, std::numeric_limits<double>::quiet_NaN(), dt_s,
                   feed_forward);
  }
  return Compute(setpoint - measurement, derivative_term, dt_s, feed_forward);
}

double Pid::UpdateWithRate(double error, double measurement_rate, double dt_s,
                           double feed_forward) {
  if (!std::isfinite(error) || !std::isfinite(measurement_rate) || !std::isfinite(dt_s) ||
      !(dt_s > 0) || !std::isfinite(feed_forward)) {
    ++rejected_;
    return last_output_;
  }
  return Compute(error, -gains_.kd * measurement_rate, dt_s, feed_forward);
}

double Pid::Compute(double error, double derivative_term, double dt_s, double feed_forward) {
  const PidGains& g = gains_;
  double d = 0;
  if (std::isfinite(derivative_term)) {
    if (g.derivative_cutoff_hz > 0) {
      // From rest: a measurement step passes a fraction alpha, then decays.
      const double alpha = 1 - std::exp(-2 * M_PI * g.derivative_cutoff_hz * dt_s);
      derivative_filtered_ += alpha * (derivative_term - derivative_filtered_);
    } else {
      derivative_filtered_ = derivative_term;
    }
    d = derivative_filtered_;
  }
  const double p = g.kp * error;
  if (integrating_) {
    const double candidate =
        std::clamp(integral_ + g.ki * error * dt_s, -g.max_integral, g.max_integral);
    const double raw = p + candidate + d + feed_forward;
    // Anti-windup: no integration that pushes a saturated output further out.
    const bool saturated_further =
        std::abs(raw) > g.max_output && (candidate - integral_) * raw > 0;
    if (!saturated_further) integral_ = candidate;
  }
  last_output_ = std::clamp(p + integral_ + d + feed_forward, -g.max_output, g.max_output);
  return last_output_;
}

}  // namespace kestrel::agent::control
