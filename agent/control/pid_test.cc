#include "agent/control/pid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace kestrel::agent::control {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

PidGains Gains(double kp, double ki, double kd) {
  PidGains g;
  g.kp = kp;
  g.ki = ki;
  g.kd = kd;
  return g;
}

TEST(PidTest, ProportionalIntegralAndDerivativeTerms) {
  Pid p(Gains(2, 0, 0));
  EXPECT_DOUBLE_EQ(p.Update(1.5, 0.5, 0.01), 2.0);

  Pid i(Gains(0, 3, 0));
  double out = 0;
  for (int k = 0; k < 100; ++k) out = i.Update(1, 0.5, 0.01);  // ∫e = 0.5 × 1 s
  EXPECT_NEAR(out, 1.5, 1e-12);
  EXPECT_NEAR(i.integral(), 1.5, 1e-12);

  // Derivative on the measurement: a measurement rising at 2 /s gives −kd · 2.
  Pid d(Gains(0, 0, 0.5));
  EXPECT_DOUBLE_EQ(d.Update(0, 0, 0.01), 0);  // no history on the first call
  EXPECT_NEAR(d.Update(0, 0.02, 0.01), -1.0, 1e-12);
  EXPECT_NEAR(d.Update(0, 0.04, 0.01), -1.0, 1e-12);
  // With a provided rate.
  Pid r(Gains(1, 0, 0.5));
  EXPECT_NEAR(r.UpdateWithRate(0.3, 2.0, 0.01), 0.3 - 1.0, 1e-12);
}

TEST(PidTest, NoDerivativeKickOnASetpointStep) {
  Pid pid(Gains(1, 0, 0.5));
  pid.Update(0, 0, 0.01);
  pid.Update(0, 0, 0.01);
  // The setpoint jumps by 1, the measurement stays: only the P term moves.
  EXPECT_NEAR(pid.Update(1, 0, 0.01), 1.0, 1e-12);
}

TEST(PidTest, DerivativeLowPassSmoothsAStepInTheMeasurement) {
  PidGains g = Gains(0, 0, 1);
  g.derivative_cutoff_hz = 5;
  Pid pid(g);
  pid.Update(0, 0, 0.01);
  pid.Update(0, 0, 0.01);
  const double first = pid.Update(0, 0.01, 0.01);  // unfiltered: −1
  const double alpha = 1 - std::exp(-2 * M_PI * 5 * 0.01);
  EXPECT_NEAR(first, -alpha, 1e-9);
  const double next = pid.Update(0, 0.01, 0.01);  // the raw derivative is 0 again
  EXPECT_NEAR(next, -alpha * (1 - alpha), 1e-9);
}

TEST(PidTest, OutputLimitAndAntiWindup) {
  PidGains g = Gains(1, 10, 0);
  g.max_output = 2;
  g.max_integral = 5;
  Pid pid(g);
  double out = 0;
  // A large error for a long time: the output saturates, the integral stops growing there.
  for (int k = 0; k < 1000; ++k) out = pid.Update(10, 0, 0.01);
  EXPECT_DOUBLE_EQ(out, 2);
  EXPECT_LT(pid.integral(), 0.2);  // stopped as soon as P + I passed the limit
  // Reversing the error unwinds at once: the output leaves saturation after a single step.
  out = pid.Update(-0.5, 0, 0.01);
  EXPECT_LT(out, 0);

  // Without an output limit the integral is clamped at max_integral.
  PidGains h = Gains(0, 10, 0);
  h.max_integral = 0.7;
  Pid clamped(h);
  for (int k = 0; k < 1000; ++k) out = clamped.Update(1, 0, 0.01);
  EXPECT_DOUBLE_EQ(clamped.integral(), 0.7);
  EXPECT_DOUBLE_EQ(out, 0.7);

  // The feed-forward counts toward saturation.
  PidGains f = Gains(0, 1, 0);
  f.max_output = 1;
  Pid ff(f);
  for (int k = 0; k < 1000; ++k) out = ff.Update(1, 0, 0.01, 0.9);
  EXPECT_DOUBLE_EQ(out, 1);
  EXPECT_NEAR(ff.integral(), 0.1, 0.011);
}

TEST(PidTest, ConditionalIntegrationAndSetIntegral) {
  Pid pid(Gains(0, 1, 0));
  pid.set_integrating(false);
  for (int k = 0; k < 100; ++k) pid.Update(1, 0, 0.01);
  EXPECT_EQ(pid.integral(), 0);
  pid.set_integrating(true);
  pid.set_integral(0.25);
  EXPECT_DOUBLE_EQ(pid.Update(0, 0, 0.01), 0.25);
  pid.Reset();
  EXPECT_EQ(pid.integral(), 0);
  EXPECT_EQ(pid.last_output(), 0);
}

TEST(PidTest, NonFiniteInputKeepsTheLastOutputAndIsCounted) {
  Pid pid(Gains(1, 1, 0.1));
  const double good = pid.Update(1, 0, 0.01);
  EXPECT_EQ(pid.Update(kNaN, 0, 0.01), good);
  EXPECT_EQ(pid.Update(1, kInf, 0.01), good);
  EXPECT_EQ(pid.Update(1, 0, kNaN), good);
  EXPECT_EQ(pid.Update(1, 0, 0), good);  // no time step
  EXPECT_EQ(pid.UpdateWithRate(kNaN, 0, 0.01), good);
  EXPECT_EQ(pid.UpdateWithRate(0, kNaN, 0.01), good);
  EXPECT_EQ(pid.Update(1, 0, 0.01, kNaN), good);
  EXPECT_EQ(pid.rejected_inputs(), 7u);
  EXPECT_TRUE(std::isfinite(pid.integral()));
  EXPECT_TRUE(std::isfinite(pid.Update(1, 0.01, 0.01)));
}

TEST(PidTest, ValidateNamesTheBadGain) {
  EXPECT_EQ(ValidatePidGains(PidGains{}), "");
  PidGains g;
  g.kp = -1;
  g.max_output = 0;
  const std::string error = ValidatePidGains(g, "yaw");
  EXPECT_NE(error.find("yaw.kp = -1"), std::string::npos) << error;
  EXPECT_NE(error.find("yaw.max_output"), std::string::npos) << error;
  g = PidGains{};
  g.ki = kNaN;
  EXPECT_NE(ValidatePidGains(g).find("pid.ki"), std::string::npos);
  EXPECT_THROW(Pid{g}, std::invalid_argument);
}

}  // namespace
}  // namespace kestrel::agent::control
