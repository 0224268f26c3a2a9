#include "agent/sim/twin.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace kestrel::agent::sim {
namespace {

// Each component draws from its own stream, so adding one never changes another's numbers.
uint64_t SubSeed(uint64_t seed, uint64_t component) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ull * (component + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// The nearest of a reading's segments, NaN when none saw anything.
double NearestFinite(const std::vector<float>& ranges) {
  double best = NAN;
  for (const float r : ranges) {
    if (std::isfinite(r) && !(r >= best)) best = r;
  }
  return best;
}

}  // namespace

std::unique_ptr<Twin> Twin::Create(const std::string& world_path, const TwinConfig& config,
                                   uint64_t seed, std::string* error, bool with_camera) {
  std::unique_ptr<Twin> t(new Twin(config));
  const double half_extent = 0.5 * std::max(config.vehicle.size_m.x(), config.vehicle.size_m.y());
  *error = LoadWorld(world_path, &t->world_, half_extent);
  if (!error->empty()) return nullptr;
  t->view_ = t->world_.At(0);
  try {
    t->dynamics_ = std::make_unique<VehicleDynamics>(config.vehicle, &t->world_);
    if (config.start_override) t->world_.start = *config.start_override;
    t->dynamics_->Reset(Time{0}, t->world_.start.position_m, t->world_.start.yaw_rad);
    t->flight_controller_ = std::make_unique<FlightControllerSim>(config.flight_controller,
                                                                  config.vehicle, SubSeed(seed, 0));
    AirflowOptions air;
    air.gust_strength_n = t->world_.airflow.gust_strength_n;
    air.gust_mean_interval_s = t->world_.airflow.gust_mean_interval_s;
    air.gust_duration_s = t->world_.airflow.gust_duration_s;
    t->airflow_ = std::make_unique<Airflow>(air, SubSeed(seed, 1));
    t->imu_ = std::make_unique<ImuSim>(config.imu, SubSeed(seed, 2));
    t->laser_ = std::make_unique<LaserSim>(config.laser, &t->view_, SubSeed(seed, 3));
    t->range_down_ = std::make_unique<RangeSensorSim>(
        config.range_sensors, drivers::RangeDirection::kDown, &t->view_, SubSeed(seed, 4));
    t->range_up_ = std::make_unique<RangeSensorSim>(
        config.range_sensors, drivers::RangeDirection::kUp, &t->view_, SubSeed(seed, 5));
    t->ir_ = std::make_unique<IrTrackingSim>(config.ir_tracking, &t->view_, SubSeed(seed, 6));
  } catch (const std::exception& e) {
    *error = std::string("the twin's devices are unusable: ") + e.what();
    return nullptr;
  }
  if (with_camera) {
    t->camera_ = std::make_unique<AravisFakeCamera>(config.camera, &t->world_, SubSeed(seed, 7));
    *error = t->camera_->Open("Fake_1");
    if (!error->empty()) return nullptr;
  }
  t->period_ = t->dynamics_->period();
  t->truth_period_ = Seconds(1.0 / config.truth_log_rate_hz);
  // The sensors start from the initial truth, as a powered-on vehicle does.
  const BodyState& s = t->dynamics_->state();
  t->imu_->Update(s);
  t->laser_->Update(s);
  t->range_down_->Update(s);
  t->range_up_->Update(s);
  t->ir_->Update(s);
  if (t->camera_) t->camera_->Update(s);
  return t;
}

void Twin::AdvanceTo(Time now) {
  while (now_ + period_ <= now) Step();
}

void Twin::Step() {
  const BodyState& before = dynamics_->state();
  const RotorForces rotors = flight_controller_->Update(before);
  dynamics_->SetRotorCommands(rotors);
  dynamics_->SetExternalForce(airflow_->ForceAt(now_));
  dynamics_->Step();
  now_ += period_;
  ++steps_;
  view_.MoveTo(ToSeconds(now_));
  const BodyState& s = dynamics_->state();
  imu_->Update(s);
  laser_->Update(s);
  range_down_->Update(s);
  range_up_->Update(s);
  ir_->Update(s);
  if (camera_) camera_->Update(s);
  if (truth_log_ && now_ >= next_truth_) {
    WriteTruth();
    next_truth_ += truth_period_;
  }
}

void Twin::WriteTruth() {
  TruthRow row;
  row.body = dynamics_->state();
  row.pitch_bias_rad = flight_controller_->pitch_bias_rad();
  row.gyro_bias_radps = imu_->gyro_bias_radps();
  row.accel_bias_mps2 = imu_->accel_bias_mps2();
  row.range_down_true_m = NearestFinite(range_down_->last_reading_truth_m());
  row.range_up_true_m = NearestFinite(range_up_->last_reading_truth_m());
  row.battery_percent = flight_controller_->Status().battery_percent;
  row.contacts = static_cast<int>(dynamics_->contacts().size());
  truth_log_->Write(row);
}

}  // namespace kestrel::agent::sim
