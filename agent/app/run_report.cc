#include "agent/app/run_report.h"

#include <cmath>
#include <nlohmann/json.hpp>

namespace kestrel::agent::app {

std::string RunReportJson(const Agent& agent, const std::string& world_path, uint64_t seed,
                          const std::string& truth_log_path, const std::string& estimate_log_path) {
  const RunFigures f = agent.figures();
  nlohmann::json j;
  j["world"] = world_path;
  j["seed"] = seed;
  j["duration_s"] = f.duration_s;
  nlohmann::json collisions = nlohmann::json::array();
  for (const sim::Contact& c : agent.twin().dynamics().contacts()) {
    collisions.push_back(
        {{"time_s", ToSeconds(c.time)},
         {"position_m", {c.position_world.x(), c.position_world.y(), c.position_world.z()}},
         {"point_m", {c.point_world.x(), c.point_world.y(), c.point_world.z()}},
         {"speed_mps", c.speed_mps},
         {"what", c.what}});
  }
  j["collisions"] = collisions;
  j["min_obstacle_distance_m"] = f.min_obstacle_distance_m;
  j["path_length_m"] = f.path_length_m;
  // The collision guard and the control, as the agent ran them.
  j["safety"] = {{"collision_alarms", f.collision_alarms},
                 {"velocity_limited_ticks", f.velocity_limited_ticks},
                 {"failsafe", protocol::ToString(agent.failsafe().state())}};
  j["control"] = {{"pitch_bias_estimate_rad", f.pitch_bias_estimate_rad},
                  {"pitch_bias_truth_rad", f.pitch_bias_truth_rad}};
  // The camera pipeline's counters, when it ran (--camera).
  if (const camera::CameraPipeline* cam = agent.camera()) {
    const camera::CameraPipelineCounters c = cam->counters();
    const camera::CameraDeviceStats d = cam->device_stats();
    const camera::InterleaveStats s = cam->interleave_stats(Seconds(f.duration_s));
    const camera::FrameStreamerStats st = cam->streamer_stats(Seconds(f.duration_s));
    j["camera"] = {
        {"frames", c.frames},
        {"overviews", c.overviews},
        {"details", c.details},
        {"processing_errors", c.processing_errors},
        {"settings_refused", c.settings_refused},
        {"frames_without_pose", c.frames_without_pose},
        {"objects_selected", c.objects_selected},
        {"switch_to_detail_mean_s", s.switch_to_detail.mean_s},
        {"switch_to_overview_mean_s", s.switch_to_overview.mean_s},
        {"overviews_per_detail", s.choice.overviews_per_detail},
        {"sent", st.of(camera::FrameMode::kOverview).sent + st.of(camera::FrameMode::kDetail).sent},
        {"dropped", st.of(camera::FrameMode::kOverview).DroppedTotal() +
                        st.of(camera::FrameMode::kDetail).DroppedTotal()},
        {"device_frames", d.frames_delivered},
        {"device_timeouts", d.timeouts},
        {"device_disconnects", d.disconnects},
        {"recorded", cam->recorder_stats().frames_written},
        {"last_error", c.last_error}};
  }
  j["truth_log"] = truth_log_path;
  j["estimate_log"] = estimate_log_path;
  j["sensors"] = {{"laser_scans", f.scans},
                  {"imu_samples", f.imu_samples},
                  {"range_readings", f.range_readings},
                  {"ir_reports", f.ir_reports},
                  {"physics_steps", f.physics_steps}};
  // The estimate against the twin's truth: the localization's accuracy over this run.
  const LocalizationFigures& l = f.localization;
  j["localization"] = {{"samples", l.samples},
                       {"planar_rms_m", l.planar_rms_m},
                       {"planar_max_m", l.planar_max_m},
                       {"yaw_rms_deg", l.yaw_rms_deg},
                       {"yaw_max_deg", l.yaw_max_deg},
                       {"altitude_rms_m", l.altitude_rms_m},
                       {"altitude_max_m", l.altitude_max_m},
                       {"scans_used", l.scans_used},
                       {"ticks_degraded", l.ticks_degraded},
                       {"ticks_lost", l.ticks_lost},
                       {"cloud_points", l.cloud_points},
                       {"cloud_dropped", l.cloud_dropped},
                       {"levels", l.levels},
                       {"walls", l.walls},
                       {"map_layers", l.map_layers}};
  // The levels map as it ends (a multi-floor flight must end with its floors), and what became
  // of every range reading.
  nlohmann::json levels = nlohmann::json::array();
  for (const slam::Level& level : agent.localization().altitude().levels()) {
    levels.push_back({{"id", level.id},
                      {"kind", level.kind == slam::LevelKind::kGround ? "ground" : "ceiling"},
                      {"elevation_m", level.elevation_m},
                      {"stddev_m", std::sqrt(level.variance_m2)},
                      {"min_xy_m", {level.min_xy_m.x(), level.min_xy_m.y()}},
                      {"max_xy_m", {level.max_xy_m.x(), level.max_xy_m.y()}},
                      {"observations", level.observations},
                      {"sloped", level.sloped}});
  }
  j["localization"]["levels_map"] = levels;
  const slam::RangeReadingCounts& rc = agent.localization().range_counts();
  j["localization"]["range_readings"] = {{"used", rc.used},
                                         {"no_surface", rc.no_surface},
                                         {"sloped", rc.sloped},
                                         {"rejected", rc.rejected}};
  j["telemetry_messages"] = f.telemetry_messages;
  const control::VehicleState s = agent.vehicle_state();
  j["final_position_m"] = {s.position_m.x(), s.position_m.y(), s.position_m.z()};
  j["final_mode"] = protocol::ToString(agent.mode());
  j["final_battery_percent"] = s.battery_percent;
  if (const MissionExecutor* m = agent.mission()) {
    j["mission"] = {{"finished", m->finished()},
                    {"succeeded", m->succeeded()},
                    {"steps_completed", m->steps_completed()},
                    {"failure", m->failure()}};
  }
  if (!agent.run_error().empty()) j["run_error"] = agent.run_error();
  nlohmann::json events = nlohmann::json::array();
  for (const link::LinkEventRecord& e : agent.operator_link().records()) {
    events.push_back({{"time_s", ToSeconds(e.time)}, {"text", e.text}});
  }
  j["link_events"] = events;
  uint64_t rejected = 0;
  for (uint64_t r : agent.operator_link().endpoint().rejected()) rejected += r;
  j["rejected_datagrams"] = rejected;
  return j.dump(2) + "\n";
}

std::string ReportSidecarPath(const std::string& report_path, const std::string& suffix) {
  const std::string ext = ".json";
  const bool has_ext = report_path.size() > ext.size() &&
                       report_path.compare(report_path.size() - ext.size(), ext.size(), ext) == 0;
  return (has_ext ? report_path.substr(0, report_path.size() - ext.size()) : report_path) + suffix;
}

}  // namespace kestrel::agent::app
