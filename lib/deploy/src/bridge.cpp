// The MuJoCo bridge (bridge.h).
#include "sh/deploy/bridge.h"

#include <mujoco/mujoco.h>
#include <time.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <limits>
#include <mutex>
#include <random>
#include <thread>

#include "sh/control/g1_gains.h"
#include "sh/control/reference.h"
#include "sh/control/safety.h"
#include "sh/control/tsid.h"
#include "sh/deploy/motion_switcher.h"
#include "sh/deploy/wire.h"

namespace sh::deploy {

nlohmann::json BridgeResult::to_json() const {
  return {{"sim_time_s", sim_time_s},         {"wall_time_s", wall_time_s},
          {"steps", steps},                   {"states_published", states_published},
          {"commands_received", commands_received}, {"commands_rejected", commands_rejected},
          {"commands_ignored", commands_ignored},   {"arm_sdk_received", arm_sdk_received},
          {"fell", fell},                     {"falls", fell ? 1 : 0},
          {"fall_time_s", fall_time_s},       {"min_base_height_m", min_base_height_m},
          {"max_tilt_rad", max_tilt_rad},     {"root_drift_max_m", root_drift_max_m},
          {"controlled_s", controlled_s},     {"damped_s", damped_s},
          {"motion_service", motion_service}, {"exit_reason", exit_reason},
          {"realtime", realtime}};
}

struct SimBridge::Impl {
  BridgeOptions o;
  sim::Simulator sim;
  control::JointGains gains;
  Participant participant;
  std::mutex wake_mutex;
  std::condition_variable wake;
  std::atomic<long> arrivals{0};
  LatestReader<LowCmdMsg> lowcmd;
  LatestReader<LowCmdMsg> arm_sdk;
  Writer<LowStateMsg> lowstate;
  Writer<ImuStateMsg> torso_imu;
  std::atomic<bool> service_active;
  std::unique_ptr<MotionSwitcherService> switcher;
  // The motion service's stand-in: the whole-body tracker holding the default pose.
  control::TsidController stand;
  control::ReferenceQueue idle;
  robot::MotorCommand stand_cmd;
  std::mt19937 rng;
  std::deque<std::pair<double, LowStateMsg>> delayed;  // (publish at, message)
  int torso_site = -1, torso_body = -1;

  explicit Impl(const BridgeOptions& opt)
      : o(opt), sim(opt.sim), gains(control::g1_gains(sim.robot())), participant(opt.dds),
        lowcmd(participant, &unitree_hg_msg_dds__LowCmd__desc, "rt/lowcmd",
               [this](const LowCmdMsg& m) { return !o.check_crc || crc_ok(m); },
               [this](const LowCmdMsg&, double) { notify(); }),
        arm_sdk(participant, &unitree_hg_msg_dds__LowCmd__desc, "rt/arm_sdk", {},
                [this](const LowCmdMsg&, double) { notify(); }),
        lowstate(participant, &unitree_hg_msg_dds__LowState__desc, "rt/lowstate"),
        torso_imu(participant, &unitree_hg_msg_dds__IMUState__desc, "rt/secondary_imu"),
        service_active(!opt.motion_service.empty()), stand(sim.robot(), gains), idle(gains.default_q),
        rng(opt.seed) {
    switcher = std::make_unique<MotionSwitcherService>(participant, o.motion_service,
                                                       [this](const std::string& mode) { service_active = !mode.empty(); });
    torso_site = mj_name2id(sim.mj_model(), mjOBJ_SITE, "imu_in_torso");
    torso_body = mj_name2id(sim.mj_model(), mjOBJ_BODY, "torso_link");
  }

  void notify() {
    {
      std::lock_guard<std::mutex> lock(wake_mutex);
      ++arrivals;
    }
    wake.notify_one();
  }

  // The command of this period: the motion service's (with arm_sdk blended in) while it is
  // active, else the newest LowCmd, else nothing (motors free).
  robot::MotorCommand period_command(long step, BridgeResult* r) {
    const int n = sim.num_joints();
    LowCmdMsg msg;
    if (service_active) {
      const bool have_arm = arm_sdk.latest(&msg);
      const double w = have_arm ? std::clamp(static_cast<double>(msg.motor_cmd[kArmSdkWeightSlot].q), 0.0, 1.0) : 0.0;
      const robot::MotorCommand a = have_arm ? unpack_low_cmd(msg, n) : robot::MotorCommand::zero(n);
      if (step % 10 == 0) {
        // The service balances for the upper body the client asks for: its reference takes the
        // arm_sdk targets (weighted), the legs stay at the standing pose.
        control::QueueOutput refs = idle.tick();
        if (have_arm)
          for (auto& f : refs.window)
            for (int j = 0; j < n; ++j)
              if (gains.group[j] != control::JointGroup::kLegs && msg.motor_cmd[j].mode == 1)
                f.q[j] += w * (a.q[j] - f.q[j]);
        stand_cmd = stand.command(sim.state(), refs, gains);
      }
      robot::MotorCommand c = stand_cmd;
      if (have_arm) {
        for (int j = 0; j < n; ++j) {
          if (gains.group[j] == control::JointGroup::kLegs || msg.motor_cmd[j].mode != 1) continue;
          c.q[j] += w * (a.q[j] - c.q[j]);
          c.dq[j] += w * (a.dq[j] - c.dq[j]);
          c.kp[j] += w * (a.kp[j] - c.kp[j]);
          c.kd[j] += w * (a.kd[j] - c.kd[j]);
          c.tau[j] += w * (a.tau[j] - c.tau[j]);
        }
      }
      return c;
    }
    if (lowcmd.latest(&msg)) return unpack_low_cmd(msg, n);
    return robot::MotorCommand::zero(n);
  }

  ImuStateMsg torso_state() const {
    ImuStateMsg imu{};
    const mjModel* m = sim.mj_model();
    const mjData* d = sim.mj_data();
    const mjtObj type = torso_site >= 0 ? mjOBJ_SITE : mjOBJ_BODY;
    const int id = torso_site >= 0 ? torso_site : torso_body;
    if (id < 0) return imu;
    mjtNum quat[4];
    if (type == mjOBJ_SITE) {
      mju_mat2Quat(quat, d->site_xmat + 9 * id);
    } else {
      mju_copy4(quat, d->xquat + 4 * id);
    }
    mjtNum v[6];
    mj_objectVelocity(m, d, type, id, v, 1);  // local frame: (angular, linear)
    for (int k = 0; k < 4; ++k) imu.quaternion[k] = static_cast<float>(quat[k]);
    for (int k = 0; k < 3; ++k) imu.gyroscope[k] = static_cast<float>(v[k]);
    return imu;
  }

  void publish(double now, BridgeResult* r) {
    const double t = sim.time();
    const BridgeFaults& f = o.faults;
    if (f.stop_at_s >= 0 && t >= f.stop_at_s) return;
    robot::LowState s = sim.state();
    s.mode_machine = static_cast<uint8_t>(o.mode_machine);
    s.tick = static_cast<uint32_t>(std::lround(t * 1000.0));
    if (f.nan_at_s >= 0 && t >= f.nan_at_s) s.q[0] = std::numeric_limits<double>::quiet_NaN();
    LowStateExtras extras;
    if (f.select_at_s >= 0 && t >= f.select_at_s) set_remote_buttons(kSelect, extras.wireless_remote);
    LowStateMsg msg;
    pack_low_state(s, extras, &msg);
    if (f.corrupt_crc_at_s >= 0 && t >= f.corrupt_crc_at_s) msg.crc ^= 0x5A5A5A5Au;
    if (f.drop_rate > 0 && std::uniform_real_distribution<double>(0, 1)(rng) < f.drop_rate) return;
    if (f.delay_s > 0) {
      delayed.emplace_back(now + f.delay_s, msg);
    } else {
      lowstate.write(msg);
      ++r->states_published;
    }
    while (!delayed.empty() && delayed.front().first <= now) {
      lowstate.write(delayed.front().second);
      delayed.pop_front();
      ++r->states_published;
    }
    torso_imu.write(torso_state());
  }

  void track_truth(BridgeResult* r, const Eigen::Vector3d& start) {
    const robot::Truth tr = sim.truth();
    r->min_base_height_m = std::min(r->min_base_height_m, tr.base_pos.z());
    r->max_tilt_rad = std::max(r->max_tilt_rad, control::tilt_from_quat(tr.base_quat));
    r->root_drift_max_m = std::max(r->root_drift_max_m, (tr.base_pos - start).head<2>().norm());
    if (!r->fell && tr.base_pos.z() < o.fall_height_m) {
      r->fell = true;
      r->fall_time_s = sim.time();
    }
  }

  BridgeResult run(const std::atomic<bool>* stop) {
    BridgeResult r;
    // The simulated robot's own loop: real-time where permitted, as the robot's is.
    r.realtime = set_realtime(o.realtime_priority);
    sim.reset(gains.default_q);
    stand.reset();
    const Eigen::Vector3d start = sim.truth().base_pos;
    r.min_base_height_m = start.z();
    const double pd = sim.pd_period();
    const long period_ns = std::lround(pd * 1e9);
    const auto wall0 = std::chrono::steady_clock::now();
    PeriodClock clock(pd);
    long seen = 0;
    double last_command = -1;
    long received_seen = 0, lowcmd_seen = 0;  // counts at the last period
    for (;;) {
      if (stop && stop->load()) {
        r.exit_reason = "stopped";
        break;
      }
      int steps = 1;
      if (o.lockstep) {
        std::unique_lock<std::mutex> lock(wake_mutex);
        wake.wait_for(lock, std::chrono::nanoseconds(period_ns), [&] { return arrivals.load() != seen; });
        const long now_arrivals = arrivals.load();
        steps = static_cast<int>(std::min<long>(now_arrivals - seen, 5));
        seen = now_arrivals;
      } else {
        clock.wait();
      }
      const double now = host_now();
      const long lowcmds = lowcmd.count(), received = lowcmds + arm_sdk.count();
      if (received > received_seen) last_command = now;
      if (service_active) r.commands_ignored += lowcmds - lowcmd_seen;  // rt/lowcmd is not obeyed then
      received_seen = received;
      lowcmd_seen = lowcmds;
      for (int k = 0; k < steps; ++k) {
        const robot::MotorCommand cmd = period_command(r.steps, &r);
        sim.step(cmd);
        ++r.steps;
        if (cmd.kp.maxCoeff() > 0) {
          r.controlled_s += pd;
          track_truth(&r, start);
        } else {
          r.damped_s += pd;
        }
      }
      publish(now, &r);
      if (o.duration_s > 0 && sim.time() >= o.duration_s) {
        r.exit_reason = "duration";
        break;
      }
      if (o.idle_exit_s > 0 && last_command >= 0 && now - last_command > o.idle_exit_s) {
        r.exit_reason = "no commands for " + std::to_string(o.idle_exit_s) + " s";
        break;
      }
    }
    r.sim_time_s = sim.time();
    r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    r.commands_received = lowcmd.count();
    r.commands_rejected = lowcmd.rejected();
    r.arm_sdk_received = arm_sdk.count();
    r.motion_service = switcher->mode();
    return r;
  }
};

SimBridge::SimBridge(const BridgeOptions& options) : impl_(std::make_unique<Impl>(options)) {}
SimBridge::~SimBridge() = default;
BridgeResult SimBridge::run(const std::atomic<bool>* stop) { return impl_->run(stop); }
sim::Simulator& SimBridge::simulator() { return impl_->sim; }

}  // namespace sh::deploy
