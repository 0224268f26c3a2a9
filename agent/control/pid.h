#pragma once
// A PID regulator for the flight loops (the paper's "each control loop has been implemented with
// PID regulators", confined-space LRF inspection, "Dynamic model and low-level control").
// Passive and thread-free: the caller passes the time step. The derivative acts on the measurement
// (or on a rate the caller provides), so a setpoint step gives no kick; the integral is clamped
// and frozen while the output saturates in the direction it would push (anti-windup).

#include <cstdint>
#include <limits>
#include <string>

namespace kestrel::agent::control {

// Gains in the loop's own units: output per unit of error (kp), per unit of error·second (ki),
// per unit of error per second (kd, seconds × kp units).
struct PidGains {
  double kp = 0;
  double ki = 0;
  double kd = 0;
  // Bound on the integral term |ki ∫e|, in output units.
  double max_integral = std::numeric_limits<double>::infinity();
  // Bound on |output| (feed-forward included).
  double max_output = std::numeric_limits<double>::infinity();
  // First-order low-pass on the derivative term; 0 leaves it unfiltered.
  double derivative_cutoff_hz = 0;
};

// Returns "" when the gains are usable, else what is wrong, prefixed with `where`.
std::string ValidatePidGains(const PidGains& gains, const std::string& where = "pid");

class Pid {
 public:
  // Keeps a copy of gains; throws std::invalid_argument when ValidatePidGains complains.
  explicit Pid(const PidGains& gains);

  // Returns the output for the error setpoint − measurement over dt_s, with feed_forward added
  // before the output limit; the derivative is the measurement's finite difference (none on the
  // first call after Reset). Non-finite input or dt_s <= 0 returns the last output and is counted.
  double Update(double setpoint, double measurement, double dt_s, double feed_forward = 0);

  // Returns the output for a given error (for wrapped angles) with the derivative term taken from
  // the measurement's rate (−kd · measurement_rate) over dt_s; otherwise as Update.
  double UpdateWithRate(double error, double measurement_rate, double dt_s,
                        double feed_forward = 0);

  // Clears the integral, the derivative's history and the last output.
  void Reset();

  // While integrating is false, the integral holds its value (conditional integration).
  void set_integrating(bool integrating) { integrating_ = integrating; }

  // The integral term ki ∫e, in output units; set_integral clamps to max_integral.
  double integral() const { return integral_; }
  void set_integral(double value);
  double last_output() const { return last_output_; }
  const PidGains& gains() const { return gains_; }
  // Calls refused for non-finite input or a non-positive time step.
  uint64_t rejected_inputs() const { return rejected_; }

 private:
  double Compute(double error, double derivative_term, double dt_s, double feed_forward);

  const PidGains gains_;
  double integral_ = 0;
  double last_output_ = 0;
  double derivative_filtered_ = 0;
  double previous_measurement_ = 0;
  bool have_previous_ = false;
  bool integrating_ = true;
  uint64_t rejected_ = 0;
};

}  // namespace kestrel::agent::control
