// The deploy runtime: state machine, writer and control threads (deploy.h).
#include "sh/deploy/deploy.h"

#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "sh/control/reference.h"
#include "sh/deploy/motion_switcher.h"
#include "sh/deploy/record.h"
#include "sh/deploy/wire.h"

namespace sh::deploy {

const char* phase_name(Phase p) {
  switch (p) {
    case Phase::kWaitState: return "wait_state";
    case Phase::kDamping: return "damping";
    case Phase::kRamp: return "ramp";
    case Phase::kHold: return "hold";
    case Phase::kStream: return "stream";
    case Phase::kStop: return "stop";
    case Phase::kDone: return "done";
  }
  return "?";
}

namespace {

PeriodStats summarize(std::vector<double> ms) {
  PeriodStats s;
  s.samples = static_cast<long>(ms.size());
  if (ms.empty()) return s;
  double sum = 0;
  for (double v : ms) sum += v;
  s.mean_ms = sum / ms.size();
  std::sort(ms.begin(), ms.end());
  auto q = [&](double p) { return ms[std::min(ms.size() - 1, static_cast<size_t>(p * (ms.size() - 1) + 0.5))]; };
  s.p50_ms = q(0.5);
  s.p99_ms = q(0.99);
  s.max_ms = ms.back();
  return s;
}

nlohmann::json to_json(const PeriodStats& s) {
  return {{"p50_ms", s.p50_ms}, {"p99_ms", s.p99_ms}, {"max_ms", s.max_ms}, {"mean_ms", s.mean_ms}, {"samples", s.samples}};
}

// SIGINT / SIGTERM seen (stop_on_signals); the writer turns it into a stop request.
std::atomic<int> g_signals{0};
void on_signal(int) {
  if (g_signals.fetch_add(1) >= 1) _exit(130);  // a second signal: out at once
}

control::SafetyOptions with_mode_machine(control::SafetyOptions so, int mode_machine) {
  so.expected_mode_machine = mode_machine;
  return so;
}

// The joints rt/arm_sdk drives: the waist and both arms.
std::vector<bool> arm_sdk_joints(const control::JointGains& gains) {
  std::vector<bool> on(gains.group.size());
  for (size_t j = 0; j < on.size(); ++j) on[j] = gains.group[j] != control::JointGroup::kLegs;
  return on;
}

}  // namespace

nlohmann::json DeployResult::to_json() const {
  nlohmann::json j;
  j["completed"] = completed;
  j["stop_reason"] = stop_reason;
  j["fault"] = control::fault_name(fault);
  j["fault_detail"] = fault_detail;
  j["fault_time_s"] = fault_time_s;
  j["stop_request_s"] = stop_request_s;
  j["first_damping_s"] = first_damping_s;
  j["release"] = release;
  j["mode_machine"] = mode_machine;
  j["states_received"] = states_received;
  j["crc_failures"] = crc_failures;
  j["commands_written"] = commands_written;
  j["commands_refused"] = commands_refused;
  j["writer_periods"] = periods;
  j["control_ticks"] = control_ticks;
  j["guard_clamps"] = guard_clamps;
  j["queue_jumps"] = queue_jumps;
  j["writer_period"] = sh::deploy::to_json(writer_period);
  j["state_age"] = sh::deploy::to_json(state_age);
  j["control_compute"] = sh::deploy::to_json(control_compute);
  j["write_call"] = sh::deploy::to_json(write_call);
  j["queue_depth_max_s"] = queue_depth_max_s;
  j["streamed_s"] = streamed_s;
  j["realtime_scheduling"] = realtime_scheduling;
  j["control_realtime"] = control_realtime;
  j["first_reference_s"] = first_reference_s;
  for (const auto& [name, e] : tracking)
    j["tracking_error_rad"][name] = {{"rms", e.rms}, {"max", e.max}, {"samples", e.samples}};
  return j;
}

struct Deployment::Impl {
  const robot::RobotModel& model;
  control::Controller& controller;
  const control::JointGains& gains;
  ReferenceFeed& feed;
  DeployOptions o;
  const int n;
  const bool arm;
  std::vector<bool> arm_on;

  // Shared between the threads.
  std::atomic<Phase> phase{Phase::kWaitState};
  std::atomic<bool> stop_requested{false};
  std::mutex stop_mutex;
  std::string stop_why;
  std::mutex monitor_mutex;  // guards monitor
  control::SafetyMonitor monitor;
  std::mutex state_mutex;  // guards latest_state
  robot::LowState latest_state;
  std::mutex cmd_mutex;  // guards latest_cmd, have_cmd, last_cmd_time
  robot::MotorCommand latest_cmd;
  control::RefFrame latest_target;  // the reference frame latest_cmd tracks
  long latest_tick = -1;            // the control tick that made latest_cmd
  bool have_cmd = false;
  double last_cmd_time = 0;
  std::atomic<bool> go{false};
  // What the status line shows, written by the threads that own the values.
  std::atomic<long> status_written{0};
  std::atomic<double> status_queue_s{0};
  std::atomic<bool> status_damping{false};
  std::atomic<double> status_t0{0};
  std::atomic<double> status_period_max_ms{0};  // the writer's longest period since the last line
  std::atomic<double> status_age_ms{0};         // the age of the state the last command used

  double t0 = 0;           // writer start (host clock)
  std::atomic<double> ramp_t0{0};  // ramp start (host clock)
  Eigen::VectorXd ramp_q0;         // the measured pose the ramp starts from (set before it starts)
  double stream_t0 = 0;    // streaming start
  DeployResult r;
  std::vector<double> period_ms, age_ms, compute_ms, write_ms;
  control::TrackingAccumulator tracking;
  Recorder recorder;

  Impl(const robot::RobotModel& m, control::Controller& c, const control::JointGains& g, ReferenceFeed& f, DeployOptions opt)
      : model(m), controller(c), gains(g), feed(f), o(std::move(opt)), n(m.nq()), arm(o.mode == "arm"),
        arm_on(arm_sdk_joints(g)), monitor(m, with_mode_machine(o.safety, o.expected_mode_machine)), tracking(g),
        recorder(m) {
    if (o.mode != "full" && o.mode != "arm") throw std::invalid_argument("deploy mode must be full or arm, not '" + o.mode + "'");
    if (!(o.writer_hz > 0) || !(o.control_hz > 0)) throw std::invalid_argument("deploy rates must be positive");
  }

  void request_stop(const std::string& why) {
    std::lock_guard<std::mutex> lock(stop_mutex);
    if (!stop_requested) {
      stop_why = why;
      stop_requested = true;
    }
  }

  robot::LowState wait_for_state(LatestReader<LowStateMsg>& reader) {
    const double deadline = host_now() + o.wait_state_s;
    LowStateMsg msg;
    double recv = 0;
    while (host_now() < deadline) {
      if (stop_requested || g_signals.load() > 0) throw std::runtime_error("stopped while waiting for the robot's state");
      if (reader.latest(&msg, &recv) && msg.mode_machine != 0) {
        robot::LowState s = unpack_low_state(msg, n, recv);
        if (!s.q.allFinite()) throw std::runtime_error("the robot's first state has non-finite joint positions");
        return s;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    const std::string seen = reader.count() > 0 ? "states arrived, none with a mode_machine"
                             : reader.rejected() > 0 ? std::to_string(reader.rejected()) + " states failed their CRC"
                                                     : "no state arrived";
    throw std::runtime_error("no LowState on rt/lowstate (domain " + std::to_string(o.dds.domain) +
                             (o.dds.iface.empty() ? "" : ", interface " + o.dds.iface) + ") within " +
                             std::to_string(o.wait_state_s) + " s: " + seen);
  }

  robot::MotorCommand gains_command(const Eigen::VectorXd& q) const {
    robot::MotorCommand c = robot::MotorCommand::zero(n);
    c.q = q;
    c.kp = gains.kp;
    c.kd = gains.kd;
    return c;
  }

  void writer_loop(LatestReader<LowStateMsg>& reader, Writer<LowCmdMsg>* writer, robot::LowState state) {
    r.realtime_scheduling = set_realtime(o.writer_priority, o.writer_cpu);
    PeriodClock clock(1.0 / o.writer_hz);
    t0 = host_now();
    status_t0 = t0;
    ramp_q0 = state.q;
    ramp_t0 = t0;
    double prev_wake = -1, last_recv = state.received, stop_t = -1;
    bool fault_stop = false;
    double arm_weight_at_stop = 1.0, last_weight = 0.0;
    robot::MotorCommand cmd = gains_command(state.q), stop_cmd;
    control::RefFrame standing;  // what is recorded as tracked outside streaming
    standing.q = gains.default_q;
    standing.dq = Eigen::VectorXd::Zero(n);
    control::RefFrame target = standing;
    long target_tick = -1;
    phase = o.autostart ? Phase::kRamp : Phase::kDamping;
    LowStateMsg msg;
    LowCmdMsg wire;
    const uint8_t machine = state.mode_machine;
    while (phase != Phase::kDone) {
      clock.wait();
      const double now = host_now();
      if (prev_wake >= 0) {
        period_ms.push_back(1e3 * (now - prev_wake));
        if (period_ms.back() > status_period_max_ms) status_period_max_ms = period_ms.back();
      }
      prev_wake = now;
      ++r.periods;
      double recv = 0;
      bool fresh = false;
      if (reader.latest(&msg, &recv) && recv != last_recv) {
        state = unpack_low_state(msg, n, recv);
        last_recv = recv;
        fresh = true;
      }
      if (g_signals.load() > 0) request_stop("SIGINT");
      const uint16_t buttons = remote_buttons(msg.wireless_remote);
      const bool estop = buttons & kSelect;  // the remote's select: damping at once (unitree_rl_gym)
      if (buttons & kA) go = true;
      const Phase ph = phase;
      if (ph == Phase::kDamping && (buttons & kStart)) {
        ramp_q0 = state.q;
        ramp_t0 = now;
        phase = Phase::kRamp;
      }
      {
        std::lock_guard<std::mutex> lock(monitor_mutex);
        if (reader.rejected_in_a_row() >= o.max_crc_failures)
          monitor.report_fault(control::Fault::kCorruptState, now,
                               std::to_string(reader.rejected_in_a_row()) + " states in a row failed their CRC");
        if (estop) monitor.estop(now, "the remote's select button");
        monitor.check_state(state, now);
        // The controller must deliver from the ramp on; before its first command the age counts
        // from the ramp's start, so one that never answers is caught too.
        if (ph == Phase::kRamp || ph == Phase::kHold || ph == Phase::kStream) {
          std::lock_guard<std::mutex> c(cmd_mutex);
          monitor.check_command_age(have_cmd ? last_cmd_time : ramp_t0.load(), now);
        }
        if (phase != Phase::kStop && (monitor.damping() || stop_requested)) {
          if (monitor.damping()) {
            fault_stop = true;
            r.fault = monitor.fault();
            r.fault_detail = monitor.detail();
            r.fault_time_s = monitor.fault_time() - t0;
            r.stop_reason = std::string("fault: ") + control::fault_name(r.fault) + ": " + r.fault_detail;
          } else {
            std::lock_guard<std::mutex> s(stop_mutex);
            r.stop_reason = stop_why;
            r.stop_request_s = now - t0;
          }
          arm_weight_at_stop = last_weight;
          stop_cmd = cmd;
          phase = Phase::kStop;
          stop_t = now;
        }
      }
      // The control thread sees a state only after the monitor has: a bad one never reaches the
      // controller before damping is latched.
      if (fresh && !monitor.damping()) {
        std::lock_guard<std::mutex> lock(state_mutex);
        latest_state = state;
      }
      // The phase's command (recorded under this phase; the switch may move to the next).
      const Phase command_phase = phase;
      double weight = 1.0;  // arm mode's blend weight
      target = standing;
      target_tick = -1;
      switch (phase.load()) {
        case Phase::kDamping:
          cmd = monitor.damping_command(state);
          weight = 0.0;
          break;
        case Phase::kRamp:
        case Phase::kHold: {
          // The controller's command once it has one (it balances), the plain PD ramp before.
          const double a = ramp_fraction(now);
          {
            std::lock_guard<std::mutex> c(cmd_mutex);
            cmd = have_cmd ? latest_cmd : gains_command(ramp_pose(now));
          }
          weight = a;
          if (phase == Phase::kRamp && a >= 1.0) phase = Phase::kHold;
          if (phase == Phase::kHold && (o.autostart || go)) {
            stream_t0 = now;
            phase = Phase::kStream;
          }
          break;
        }
        case Phase::kStream: {
          std::lock_guard<std::mutex> c(cmd_mutex);
          if (have_cmd) cmd = latest_cmd, target = latest_target, target_tick = latest_tick;
          break;
        }
        case Phase::kStop: {
          const double since = now - stop_t;
          if (arm) {
            // A fault hands the arms back at once; a stop lets go over arm_release_s.
            cmd = stop_cmd;
            weight = fault_stop ? 0.0 : arm_weight_at_stop * std::max(0.0, 1.0 - since / o.arm_release_s);
            if (weight <= 0.0 && since >= (fault_stop ? o.damping_hold_s : o.arm_release_s)) phase = Phase::kDone;
          } else {
            cmd = monitor.damping_command(state);
            if (since >= o.damping_hold_s) phase = Phase::kDone;
          }
          if (r.first_damping_s < 0) r.first_damping_s = now - t0;
          break;
        }
        default:
          break;
      }
      if (!arm || phase != Phase::kStop) {
        std::lock_guard<std::mutex> lock(monitor_mutex);
        r.guard_clamps += monitor.guard(&cmd);
      }
      age_ms.push_back(1e3 * (now - state.received));
      status_age_ms = age_ms.back();
      if (arm) {
        pack_low_cmd(cmd, 0, machine, &wire, &arm_on);
        wire.motor_cmd[kArmSdkWeightSlot].q = static_cast<float>(std::clamp(weight, 0.0, 1.0));
        wire.crc = compute_crc(wire);
      } else {
        pack_low_cmd(cmd, 0, machine, &wire);
      }
      last_weight = weight;
      bool sent = false;
      if (writer) {
        const double w0 = host_now();
        sent = writer->write(wire);
        write_ms.push_back(1e3 * (host_now() - w0));
        ++(sent ? r.commands_written : r.commands_refused);
      }
      status_written = r.commands_written;
      status_damping = monitor.damping();
      recorder.add(now - t0, now - state.received, command_phase, state, cmd, target, target_tick, arm ? weight : 1.0,
                   sent);
    }
    r.crc_failures = reader.rejected();
    r.states_received = reader.count();
  }

  // How far the ramp is at time t, in [0, 1], and its pose then.
  double ramp_fraction(double t) const { return std::clamp((t - ramp_t0.load()) / o.ramp_s, 0.0, 1.0); }
  Eigen::VectorXd ramp_pose(double t) const {
    const double a = ramp_fraction(t);
    return (1 - a) * ramp_q0 + a * gains.default_q;
  }

  // The control thread ticks the controller from the ramp on: during the ramp and the hold its
  // window is the ramp's poses (so a standing robot keeps its balance through the whole-body
  // controller), then the ReferenceQueue's.
  void control_loop() {
    // Below the writer, above everything else: a starved controller trips the command watchdog
    // (seen under a parallel test run at normal priority: one command 62 ms late).
    r.control_realtime = set_realtime(o.writer_priority > 10 ? o.writer_priority - 10 : o.writer_priority, -1);
    PeriodClock clock(1.0 / o.control_hz);
    control::ReferenceQueue queue(gains.default_q, o.queue);
    control::ReferenceQueue standing(gains.default_q, o.queue);  // the idle window, reshaped by the ramp
    bool active = false;
    double finished_at = -1;
    while (phase != Phase::kDone) {
      clock.wait();
      const Phase ph = phase;
      if (ph == Phase::kStop) break;  // damping from here: nothing more to compute
      if (ph != Phase::kRamp && ph != Phase::kHold && ph != Phase::kStream) continue;
      if (!active) {
        controller.reset();
        active = true;
      }
      robot::LowState state;
      {
        std::lock_guard<std::mutex> lock(state_mutex);
        state = latest_state;
      }
      const double now = host_now();
      control::QueueOutput out;
      double t = 0;
      if (ph == Phase::kStream) {
        t = now - stream_t0;
        if (feed.feed(&queue, t) > 0 && r.first_reference_s < 0) r.first_reference_s = now - t0;
        r.queue_depth_max_s = std::max(r.queue_depth_max_s, queue.buffered() / o.control_hz);
      status_queue_s = queue.buffered() / o.control_hz;
        out = queue.tick();
      } else {
        out = standing.tick();
        const double dt = o.queue.window_step / o.control_hz;
        for (size_t i = 0; i < out.window.size(); ++i) {
          out.window[i].q = ramp_pose(now + i * dt);
          out.window[i].dq = (ramp_pose(now + (i + 1) * dt) - out.window[i].q) / dt;
        }
      }
      ++r.control_ticks;
      bool damping;
      {
        std::lock_guard<std::mutex> lock(monitor_mutex);
        monitor.check_reference(out, now);
        damping = monitor.damping();
      }
      if (damping) continue;
      if (ph == Phase::kStream && out.mode != control::QueueMode::kIdle) tracking.add(state.q, out.window[0]);
      const double c0 = host_now();
      // Arm mode sends the controller's waist and arm targets too: with the low PD gains a bare
      // reference sags under the upper body's weight (measured: waist 0.16 rad RMS against 0.11).
      robot::MotorCommand cmd = controller.command(state, out, gains);
      compute_ms.push_back(1e3 * (host_now() - c0));
      {
        std::lock_guard<std::mutex> lock(monitor_mutex);
        monitor.check_command(cmd, now);
        damping = monitor.damping();
      }
      if (damping) continue;  // a command that failed its checks never reaches the writer
      {
        std::lock_guard<std::mutex> lock(cmd_mutex);
        latest_cmd = std::move(cmd);
        latest_target = out.window[0];
        latest_tick = r.control_ticks;
        have_cmd = true;
        last_cmd_time = now;
      }
      if (ph != Phase::kStream) continue;
      recorder.add_stream_tick(r.control_ticks, now - t0, out.window[0]);
      r.streamed_s = t;
      r.queue_jumps = queue.jumps();
      if (feed.finished(queue)) {
        if (finished_at < 0) finished_at = t;
        if (t - finished_at >= o.tail_s) request_stop("references done");
      } else {
        finished_at = -1;
      }
      if (o.max_run_s > 0 && t >= o.max_run_s) request_stop("max_run_s");
    }
  }

  DeployResult run() {
    DdsOptions dds = o.dds;
    if (dds.realtime_priority == 0 && o.writer_priority > 5) dds.realtime_priority = o.writer_priority - 5;
    Participant participant(dds);
    LatestReader<LowStateMsg> reader(participant, &unitree_hg_msg_dds__LowState__desc, "rt/lowstate",
                                     [](const LowStateMsg& m) { return crc_ok(m); });
    std::unique_ptr<Writer<LowCmdMsg>> writer;
    if (!o.dry_run)
      writer = std::make_unique<Writer<LowCmdMsg>>(participant, &unitree_hg_msg_dds__LowCmd__desc,
                                                    arm ? "rt/arm_sdk" : "rt/lowcmd");
    robot::LowState state = wait_for_state(reader);
    r.mode_machine = state.mode_machine;
    if (o.expected_mode_machine != 0 && state.mode_machine != o.expected_mode_machine)
      throw std::runtime_error("the robot reports mode_machine " + std::to_string(state.mode_machine) + ", not " +
                               std::to_string(o.expected_mode_machine) +
                               " (g1_29dof_rev_1_0): another G1 variant; its joints and limits differ "
                               "(--any-variant to go on anyway)");
    if (!arm && o.release_motion_service && !o.dry_run) {
      MotionSwitcherClient switcher(participant);
      r.release = switcher.release(o.release_timeout_s, 5, 5.0);
      if (o.print_status) std::fprintf(stderr, "[deploy] MotionSwitcher: %s\n", r.release.c_str());
    } else {
      r.release = arm ? "arm mode: Unitree's controller stays active" : "not released (dry run or --no-release)";
    }
    {
      std::lock_guard<std::mutex> lock(state_mutex);
      latest_state = state;
    }
    std::thread status;
    std::atomic<bool> status_stop{false};
    if (o.print_status) {
      status = std::thread([&] {
        while (!status_stop) {
          std::this_thread::sleep_for(std::chrono::seconds(1));
          if (status_stop) break;
          std::fprintf(stderr,
                       "[deploy] %s t=%.1fs states %ld crc-bad %ld cmds %ld period-max %.2fms age %.1fms queue %.1fs "
                       "pending %.1fs %s\n",
                       phase_name(phase), host_now() - status_t0.load(), reader.count(), reader.rejected(),
                       status_written.load(), status_period_max_ms.exchange(0.0), status_age_ms.load(),
                       status_queue_s.load(), feed.pending_s(), status_damping ? "DAMPING" : "ok");
        }
      });
    }
    std::thread control([this] { control_loop(); });
    writer_loop(reader, writer.get(), state);
    control.join();
    status_stop = true;
    if (status.joinable()) status.join();
    r.writer_period = summarize(period_ms);
    r.state_age = summarize(age_ms);
    r.control_compute = summarize(compute_ms);
    r.write_call = summarize(write_ms);
    r.tracking = tracking.groups();
    r.joint_rms = tracking.joint_rms();
    r.completed = r.fault == control::Fault::kNone && r.stop_reason == "references done";
    if (!o.record.empty()) recorder.write(o.record);
    return r;
  }
};

Deployment::Deployment(const robot::RobotModel& model, control::Controller& controller, const control::JointGains& gains,
                       ReferenceFeed& feed, DeployOptions options)
    : impl_(std::make_unique<Impl>(model, controller, gains, feed, std::move(options))) {}
Deployment::~Deployment() = default;
DeployResult Deployment::run() { return impl_->run(); }
void Deployment::request_stop(const std::string& why) { impl_->request_stop(why); }
Phase Deployment::phase() const { return impl_->phase; }

void stop_on_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

}  // namespace sh::deploy
