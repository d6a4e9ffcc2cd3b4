#include "sh/retarget/output.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "sh/core/files.h"
#include "sh/io/npy.h"

namespace sh::retarget {
namespace {

std::vector<std::string> joint_names(const robot::RobotModel& model) {
  std::vector<std::string> n;
  for (const robot::Joint& j : model.joints) n.push_back(j.name);
  return n;
}

double deg(double rad) { return rad * 180.0 / M_PI; }

}  // namespace

void write_motion_npz(const std::filesystem::path& path, const RobotMotion& motion, const robot::RobotModel& model) {
  io::NpzMembers m;
  m["fps"] = io::make_scalar(motion.fps, io::DType::kF8);
  m["root_pos"] = io::make_array(motion.root_pos(), io::DType::kF8);
  m["root_rot"] = io::make_array(motion.root_rot(), io::DType::kF8);
  m["dof_pos"] = io::make_array(motion.dof_pos(), io::DType::kF8);
  m["dof_vel"] = io::make_array(motion.dof_vel(), io::DType::kF8);
  m["joint_names"] = io::make_string_array(joint_names(model));
  if (!model.isaaclab_index.empty()) {
    std::vector<double> idx(model.isaaclab_index.begin(), model.isaaclab_index.end());
    m["hardware_to_isaaclab"] = io::make_vector(idx, io::DType::kI4);
  }
  io::write_npz(path, m);
}

void write_motion_csv(const std::filesystem::path& path, const RobotMotion& motion, const robot::RobotModel& model) {
  std::string s = "frame,time_s,root_x,root_y,root_z,root_qw,root_qx,root_qy,root_qz";
  for (const robot::Joint& j : model.joints) s += "," + j.name;
  for (const robot::Joint& j : model.joints) s += "," + j.name + "_vel";
  s += "\n";
  char buf[64];
  for (int t = 0; t < motion.size(); ++t) {
    const RobotFrame& f = motion.frames[t];
    s += std::to_string(t);
    std::snprintf(buf, sizeof buf, ",%.6f", t / motion.fps);
    s += buf;
    auto put = [&](double v) {
      std::snprintf(buf, sizeof buf, ",%.9g", v);
      s += buf;
    };
    for (int c = 0; c < 3; ++c) put(f.root_pos[c]);
    for (int c = 0; c < 4; ++c) put(f.root_rot[c]);
    for (Eigen::Index j = 0; j < f.dof_pos.size(); ++j) put(f.dof_pos[j]);
    for (Eigen::Index j = 0; j < f.dof_vel.size(); ++j) put(f.dof_vel[j]);
    s += "\n";
  }
  write_file_atomic(path, s);
}

nlohmann::json joint_map_json(const robot::RobotModel& model) {
  nlohmann::json j;
  j["hardware_order"] = joint_names(model);
  if (!model.isaaclab_index.empty()) {
    const int n = model.nq();
    std::vector<std::string> isaac(n);
    std::vector<int> inv(n);
    for (int h = 0; h < n; ++h) {
      isaac[model.isaaclab_index[h]] = model.joints[h].name;
      inv[model.isaaclab_index[h]] = h;
    }
    j["isaaclab_order"] = isaac;
    j["hardware_to_isaaclab"] = model.isaaclab_index;
    j["isaaclab_to_hardware"] = inv;
  }
  return j;
}

nlohmann::json clip_metrics(const robot::RobotModel& model, const RetargetConfig& config,
                            const ClipResult& result, SelfCollision* collision) {
  using nlohmann::json;
  json m;
  const int T = static_cast<int>(result.ik.size());
  const int nt = static_cast<int>(config.match.size());
  m["input_frames"] = T;
  m["output_frames"] = result.motion.size();
  m["output_fps"] = result.motion.fps;
  m["human_height_m"] = result.human_height;
  m["scale_ratio"] = result.scale_ratio;
  m["seconds"] = result.seconds;
  m["frames_per_second"] = result.seconds > 0 ? T / result.seconds : 0.0;

  // Per matched body, over the IK frames.
  json bodies = json::object();
  double tracked_sum = 0;
  int tracked = 0;
  double rot_sum_all = 0;
  for (int i = 0; i < nt; ++i) {
    double ps = 0, pm = 0, rs = 0, rm = 0;
    for (const IkRecord& r : result.ik) {
      ps += r.stats.pos_error[i];
      pm = std::max(pm, r.stats.pos_error[i]);
      rs += r.stats.rot_error[i];
      rm = std::max(rm, r.stats.rot_error[i]);
    }
    const MatchEntry& e = config.match[i];
    const double pmean = T ? ps / T : 0, rmean = T ? rs / T : 0;
    const bool pos_tracked = e.pos_weight[1] > 0 || e.pos_weight[0] > 0;
    bodies[e.robot_body] = {{"human", e.human_joint}, {"position_tracked", pos_tracked},
                            {"pos_error_mean_m", pmean}, {"pos_error_max_m", pm},
                            {"rot_error_mean_deg", deg(rmean)}, {"rot_error_max_deg", deg(rm)}};
    if (pos_tracked) {
      tracked_sum += pmean;
      ++tracked;
    }
    rot_sum_all += rmean;
  }
  m["bodies"] = bodies;
  m["pos_error_mean_m"] = tracked ? tracked_sum / tracked : 0.0;  // over position-tracked bodies
  m["rot_error_mean_deg"] = nt ? deg(rot_sum_all / nt) : 0.0;
  int smax = 0;
  double ssum = 0;
  for (const IkRecord& r : result.ik) {
    ssum += r.stats.solves;
    smax = std::max(smax, r.stats.solves);
  }
  m["ik_solves_mean"] = T ? ssum / T : 0.0;
  m["ik_solves_max"] = smax;

  // Output frames: limits, velocities, feet, self-collision.
  const IkSolver ik(model, config);
  const Eigen::VectorXd lo = model.lower_limits(), hi = model.upper_limits(), vl = model.velocity_limits();
  double margin = std::numeric_limits<double>::infinity(), ik_margin = margin, vratio = 0;
  std::string margin_joint, vel_joint;
  std::vector<int> feet;
  for (const std::string& f : config.output.feet) {
    const int b = resolve_body(model, config, f).body;
    if (b >= 0 && std::find(feet.begin(), feet.end(), b) == feet.end()) feet.push_back(b);
  }
  double lowest = std::numeric_limits<double>::infinity();
  int collision_frames = 0;
  json pairs = json::object();
  robot::RobotData data = robot::make_data(model);
  for (const RobotFrame& f : result.motion.frames) {
    for (int j = 0; j < model.nq(); ++j) {
      const double q = f.dof_pos[j];
      const double mj = std::min(q - lo[j], hi[j] - q);
      if (mj < margin) {
        margin = mj;
        margin_joint = model.joints[j].name;
      }
      ik_margin = std::min(ik_margin, std::min(q - ik.lower()[j], ik.upper()[j] - q));
      if (std::isfinite(vl[j]) && vl[j] > 0) {
        const double r = std::abs(f.dof_vel[j]) / vl[j];
        if (r > vratio) {
          vratio = r;
          vel_joint = model.joints[j].name;
        }
      }
    }
    robot::forward_kinematics(model, f.root_pos, f.root_rot, f.dof_pos, &data);
    if (!feet.empty()) lowest = std::min(lowest, lowest_point(model, data, feet));
    if (collision) {
      const auto hits = collision->check(data);
      if (!hits.empty()) ++collision_frames;
      for (const auto& [a, b] : hits) {
        const std::string key = model.bodies[a].name + "|" + model.bodies[b].name;
        pairs[key] = pairs.value(key, 0) + 1;
      }
    }
  }
  m["joint_limit_margin_min_rad"] = result.motion.size() ? margin : 0.0;
  m["joint_limit_margin_joint"] = margin_joint;
  m["ik_limit_margin_min_rad"] = result.motion.size() ? ik_margin : 0.0;
  m["max_velocity_ratio"] = vratio;  // max |dof_vel| / hardware velocity limit (joints with one)
  m["max_velocity_joint"] = vel_joint;
  m["lowest_foot_height_m"] = std::isfinite(lowest) ? lowest : 0.0;
  if (collision) {
    m["self_collision_bodies"] = collision->num_bodies();  // with collision geometry
    m["self_collision_frames"] = collision_frames;
    m["self_collision_pairs"] = pairs;
  }
  return m;
}

}  // namespace sh::retarget
