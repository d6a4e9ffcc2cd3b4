// The closed loop in simulation (loop.h).
#include "sh/control/loop.h"

#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace sh::control {

namespace {
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}
}  // namespace

double resident_memory_mb() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return 0;
  long size = 0, resident = 0;
  const int n = std::fscanf(f, "%ld %ld", &size, &resident);
  std::fclose(f);
  if (n != 2) return 0;
  return resident * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

nlohmann::json RunResult::to_json() const {
  nlohmann::json j;
  j["sim_time_s"] = sim_time_s;
  j["wall_time_s"] = wall_time_s;
  j["real_time_factor"] = real_time_factor;
  j["cpu_time_s"] = cpu_time_s;
  j["real_time_factor_cpu"] = real_time_factor_cpu;
  j["control_ticks"] = control_ticks;
  j["pd_steps"] = pd_steps;
  for (const auto& [name, e] : tracking)
    j["tracking_error_rad"][name] = {{"rms", e.rms}, {"max", e.max}, {"samples", e.samples}};
  j["root_drift_m"] = root_drift_m;
  j["root_drift_max_m"] = root_drift_max_m;
  j["pelvis_height_rms_m"] = pelvis_height_rms_m;
  j["pelvis_height_max_m"] = pelvis_height_max_m;
  j["min_base_height_m"] = min_base_height_m;
  j["max_tilt_rad"] = max_tilt_rad;
  j["leg_posture_rms_rad"] = leg_posture_rms_rad;
  j["tilt_exceeded_s"] = tilt_exceeded_s;
  j["fell"] = fell;
  j["falls"] = fell ? 1 : 0;
  j["fall_time_s"] = fall_time_s;
  j["damping_time_s"] = damping_time_s;
  j["fault"] = fault_name(fault);
  j["fault_detail"] = fault_detail;
  j["fault_time_s"] = fault_time_s;
  j["first_damping_command_s"] = first_damping_command_s;
  j["injection_time_s"] = injection_time_s;
  j["commands_sent"] = commands_sent;
  j["commands_outside_limits"] = commands_outside_limits;
  j["guard_clamps"] = guard_clamps;
  j["queue_jumps"] = queue_jumps;
  j["nonfinite_torques"] = nonfinite_torques;
  j["mujoco_warnings"] = mujoco_warnings;
  nlohmann::json mem = nlohmann::json::array();
  for (const auto& [t, mb] : rss_mb) mem.push_back({{"sim_time_s", t}, {"rss_mb", mb}});
  j["memory"] = mem;
  return j;
}

RunResult run_closed_loop(robot::RobotIO& io, Controller& controller, const JointGains& gains,
                          const ReferenceMotion& refs, const RunOptions& o) {
  const int n = io.model().nq();
  if (refs.dof_pos.cols() != n) throw std::invalid_argument("references have the wrong joint count");
  if (std::abs(refs.fps - o.control_hz) > 1e-9)
    throw std::invalid_argument("references must be at the control rate (resample_reference)");
  const double pd = io.period();
  const int decimation = static_cast<int>(std::lround(1.0 / (o.control_hz * pd)));
  if (decimation < 1 || std::abs(decimation * pd * o.control_hz - 1.0) > 1e-6)
    throw std::invalid_argument("the PD period must divide the control period");
  if (o.repeats < 1) throw std::invalid_argument("repeats must be >= 1");

  io.start(gains.default_q);
  controller.reset();
  ReferenceQueue queue(gains.default_q, o.queue);
  SafetyMonitor monitor(io.model(), o.safety);
  RunResult r;
  TrackingAccumulator tracking(gains);
  double height_sq = 0;
  long height_samples = 0;
  bool tracking_now = false;  // this tick's reference is active and the robot is not in damping
  double height_ref = 0;

  const double clip_s = refs.frames() / o.control_hz;
  const double total_s = o.settle_s + o.repeats * clip_s + (o.repeats - 1) * o.gap_s + o.tail_s + 0.5;
  const long total_steps = static_cast<long>(std::ceil(total_s / pd));
  const int chunk = std::max(1, static_cast<int>(std::lround(o.stream_chunk_s * o.control_hz)));
  const int lead = std::max(1, static_cast<int>(std::lround(o.stream_lead_s * o.control_hz)));
  int rep = 0, cursor = 0;
  double next_start = o.settle_s;  // when the next repetition may start streaming
  bool streaming = false;

  const Eigen::Vector3d start_pos = io.truth().base_pos;
  r.min_base_height_m = start_pos.z();
  robot::LowState state = io.read();
  robot::MotorCommand latest = monitor.damping_command(state);
  latest.q = gains.default_q;
  latest.kp = gains.kp;
  latest.kd = gains.kd;
  bool spiked = false, nan_sent = false, pushed = false;
  double last_command_t = io.now();
  const int spike_joint = io.model().joint_index(o.inject.speed_spike_joint);
  if (o.inject.speed_spike_at_s >= 0 && spike_joint < 0)
    throw std::invalid_argument("speed_spike_joint: no joint '" + o.inject.speed_spike_joint + "'");
  double next_mem = 0, next_frame = 0;
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = thread_cpu_s();

  for (long step = 0; step < total_steps; ++step) {
    const double t = io.now();
    // Fault injections that act on the physics.
    if (o.inject.speed_spike_at_s >= 0 && !spiked && t >= o.inject.speed_spike_at_s) {
      io.kick_joint(spike_joint, o.inject.speed_spike_rad_s);
      spiked = true;
      r.injection_time_s = t;
    }
    if (o.inject.push_at_s >= 0 && !pushed && t >= o.inject.push_at_s) {
      io.push(o.inject.push_body, o.inject.push_force, o.inject.push_duration_s);
      pushed = true;
      r.injection_time_s = t;
    }
    const bool stale = o.inject.stale_state_at_s >= 0 && t >= o.inject.stale_state_at_s;
    if (stale && r.injection_time_s < 0) r.injection_time_s = t;
    if (!stale) state = io.read();

    if (step % decimation == 0) {
      // The stream producer.
      if (!streaming && rep < o.repeats && t + 1e-9 >= next_start) {
        streaming = true;
        cursor = 0;
      }
      if (streaming && queue.buffered() < lead) {
        const int end = std::min(refs.frames(), cursor + chunk);
        queue.push(refs, cursor, end);
        cursor = end;
        if (cursor >= refs.frames()) {
          streaming = false;
          ++rep;
          next_start = t + queue.buffered() / o.control_hz + o.gap_s;  // after what is buffered, plus the gap
        }
      }
      if (o.inject.nan_reference_at_s >= 0 && !nan_sent && t >= o.inject.nan_reference_at_s) {
        RefFrame bad;
        bad.q = gains.default_q;
        bad.q[n - 1] = std::numeric_limits<double>::quiet_NaN();
        bad.dq = Eigen::VectorXd::Zero(n);
        monitor.check_reference(QueueOutput{{bad}, QueueMode::kTracking, 0, false}, t);  // checked on arrival
        queue.push_frame(bad);
        nan_sent = true;
        r.injection_time_s = t;
      }
      const QueueOutput out = queue.tick();
      ++r.control_ticks;
      const RefFrame& target = out.window[0];
      // The pelvis height is compared while the stream plays (the blends carry no root height).
      tracking_now = out.mode == QueueMode::kTracking && !monitor.damping();
      height_ref = target.root_pos.z();
      if (out.mode != QueueMode::kIdle && !monitor.damping()) tracking.add(state.q, target);
      monitor.check_state(state, t);
      monitor.check_reference(out, t);
      const bool stalled = o.inject.controller_stall_at_s >= 0 && t >= o.inject.controller_stall_at_s;
      if (stalled && r.injection_time_s < 0) r.injection_time_s = t;
      if (!monitor.damping() && !stalled) {
        robot::MotorCommand cmd = controller.command(state, out, gains);
        monitor.check_command(cmd, t);
        latest = std::move(cmd);
        last_command_t = t;
      }
    }
    if (o.inject.estop_at_s >= 0 && t >= o.inject.estop_at_s && !monitor.damping()) {
      if (r.injection_time_s < 0) r.injection_time_s = t;
      monitor.estop(t, "test e-stop");
    }
    // Every command period: the state, and whether the controller's command is still fresh.
    monitor.check_state(state, t);
    monitor.check_command_age(last_command_t, t);
    robot::MotorCommand cmd = monitor.damping() ? monitor.damping_command(state) : latest;
    if (monitor.damping() && r.first_damping_command_s < 0) r.first_damping_command_s = t;
    if (!monitor.within_limits(cmd)) ++r.commands_outside_limits;  // before the clamp: it can fail
    r.guard_clamps += monitor.guard(&cmd);
    ++r.commands_sent;
    io.write(cmd);
    ++r.pd_steps;
    if (monitor.damping()) r.damping_time_s += pd;

    if (o.on_frame && io.now() >= next_frame) {
      o.on_frame();
      next_frame += 1.0 / o.frame_hz;
    }
    if (io.now() >= next_mem) {
      r.rss_mb.emplace_back(io.now(), resident_memory_mb());
      next_mem += o.memory_sample_s;
    }

    // Ground truth (simulators only).
    if (!io.has_truth()) continue;
    const robot::Truth truth = io.truth();
    r.min_base_height_m = std::min(r.min_base_height_m, truth.base_pos.z());
    const double tilt = tilt_from_quat(truth.base_quat);
    r.max_tilt_rad = std::max(r.max_tilt_rad, tilt);
    if (r.tilt_exceeded_s < 0 && tilt > o.safety.max_tilt_rad) r.tilt_exceeded_s = io.now();
    const double drift = (truth.base_pos - start_pos).head<2>().norm();
    r.root_drift_max_m = std::max(r.root_drift_max_m, drift);
    r.root_drift_m = drift;
    if (tracking_now && step % decimation == 0 && std::isfinite(height_ref)) {
      const double e = truth.base_pos.z() - height_ref;
      height_sq += e * e;
      ++height_samples;
      r.pelvis_height_max_m = std::max(r.pelvis_height_max_m, std::abs(e));
    }
    if (!r.fell && truth.base_pos.z() < o.fall_height_m) {
      r.fell = true;
      r.fall_time_s = io.now();
    }
  }
  r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  r.cpu_time_s = thread_cpu_s() - cpu0;
  r.sim_time_s = io.now();
  r.real_time_factor_cpu = r.cpu_time_s > 0 ? r.sim_time_s / r.cpu_time_s : 0;
  r.real_time_factor = r.wall_time_s > 0 ? r.sim_time_s / r.wall_time_s : 0;
  r.rss_mb.emplace_back(io.now(), resident_memory_mb());
  r.fault = monitor.fault();
  r.fault_detail = monitor.detail();
  r.fault_time_s = monitor.fault_time();
  r.queue_jumps = queue.jumps();
  const robot::Truth end = io.truth();
  r.nonfinite_torques = end.nonfinite_commands;
  r.mujoco_warnings = end.warnings;
  if (height_samples > 0) r.pelvis_height_rms_m = std::sqrt(height_sq / height_samples);
  r.leg_posture_rms_rad = tracking.leg_posture_rms();
  r.joint_rms = tracking.joint_rms();
  r.tracking = tracking.groups();
  return r;
}

}  // namespace sh::control
