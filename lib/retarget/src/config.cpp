#include "sh/retarget/config.h"

#include <cmath>
#include <stdexcept>

#include "sh/core/error.h"
#include "sh/io/config.h"
#include "sh/motion/skeleton.h"
#include "sh/robot/g1.h"
#include "sh/robot/model.h"

namespace sh::retarget {
namespace detail {
extern const char* const kDefaultConfigJson;  // generated from config/smplx_to_g1.json
}

namespace {

using nlohmann::json;

class Reader {
 public:
  explicit Reader(std::string where) : where_(std::move(where)) {}
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw Error(where_, key + ": " + problem);
  }
  const json& obj(const json& j, const std::string& key) const {
    if (!j.contains(key)) fail(key, "missing");
    if (!j[key].is_object()) fail(key, "must be an object");
    return j[key];
  }
  double num(const json& j, const std::string& key, const std::string& path, double def,
             bool required = false) const {
    if (!j.contains(key)) {
      if (required) fail(path, "missing");
      return def;
    }
    if (!j[key].is_number()) fail(path, "must be a number");
    const double v = j[key].get<double>();
    if (!std::isfinite(v)) fail(path, "must be finite");
    return v;
  }
  double positive(const json& j, const std::string& key, const std::string& path, double def) const {
    const double v = num(j, key, path, def);
    if (!(v > 0)) fail(path, "must be positive");
    return v;
  }
  double nonneg(const json& j, const std::string& key, const std::string& path, double def) const {
    const double v = num(j, key, path, def);
    if (!(v >= 0)) fail(path, "must be >= 0");
    return v;
  }
  bool flag(const json& j, const std::string& key, const std::string& path, bool def) const {
    if (!j.contains(key)) return def;
    if (!j[key].is_boolean()) fail(path, "must be true or false");
    return j[key].get<bool>();
  }
  std::string str(const json& j, const std::string& key, const std::string& path,
                  const std::string& def) const {
    if (!j.contains(key)) return def;
    if (!j[key].is_string()) fail(path, "must be a string");
    return j[key].get<std::string>();
  }
  std::vector<double> nums(const json& j, const std::string& path, std::size_t n) const {
    if (!j.is_array() || j.size() != n) fail(path, "must be a list of " + std::to_string(n) + " numbers");
    std::vector<double> v;
    for (const json& x : j) {
      if (!x.is_number() || !std::isfinite(x.get<double>())) fail(path, "must hold finite numbers");
      v.push_back(x.get<double>());
    }
    return v;
  }
  std::vector<std::pair<std::string, double>> joint_values(const json& j, const std::string& path) const {
    std::vector<std::pair<std::string, double>> out;
    if (j.is_null()) return out;
    if (!j.is_object()) fail(path, "must be an object of joint name -> angle");
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (!it.value().is_number() || !std::isfinite(it.value().get<double>())) {
        fail(path + "." + it.key(), "must be a finite number");
      }
      out.emplace_back(it.key(), it.value().get<double>());
    }
    return out;
  }

 private:
  std::string where_;
};

}  // namespace

const nlohmann::json& default_config_json() {
  static const json doc = json::parse(detail::kDefaultConfigJson);
  return doc;
}

RetargetConfig parse_config(const nlohmann::json& doc, const std::string& where) {
  const Reader r(where);
  if (!doc.is_object()) r.fail("<top>", "must be an object");
  RetargetConfig c;
  c.json = doc;
  c.robot = r.str(doc, "robot", "robot", c.robot);
  c.robot_root = r.str(doc, "robot_root", "robot_root", c.robot_root);
  c.human_root = r.str(doc, "human_root", "human_root", c.human_root);
  c.ground_height = r.num(doc, "ground_height", "ground_height", 0.0);
  c.human_height_assumption = r.positive(doc, "human_height_assumption", "human_height_assumption", 1.8);
  if (doc.contains("human_height")) {
    const json& h = r.obj(doc, "human_height");
    c.height_base = r.positive(h, "base", "human_height.base", c.height_base);
    c.height_per_beta0 = r.num(h, "per_beta0", "human_height.per_beta0", c.height_per_beta0);
    c.height_override = r.nonneg(h, "override", "human_height.override", 0.0);
  }
  if (doc.contains("input_frame")) {
    const json& in = r.obj(doc, "input_frame");
    c.face_x = r.flag(in, "face_x", "input_frame.face_x", true);
    c.canonicalize = r.flag(in, "canonicalize", "input_frame.canonicalize", c.canonicalize);
  }
  if (motion::joint_index(c.human_root) < 0) r.fail("human_root", "'" + c.human_root + "' is not an SMPL-X joint");

  // Scale table and match list.
  const json& scale = r.obj(doc, "scale");
  if (!doc.contains("match") || !doc["match"].is_array() || doc["match"].empty()) {
    r.fail("match", "must be a non-empty list");
  }
  bool root_matched = false;
  for (std::size_t i = 0; i < doc["match"].size(); ++i) {
    const json& m = doc["match"][i];
    const std::string p = "match[" + std::to_string(i) + "]";
    if (!m.is_object()) r.fail(p, "must be an object");
    MatchEntry e;
    e.robot_body = r.str(m, "robot", p + ".robot", "");
    e.human_joint = r.str(m, "human", p + ".human", "");
    if (e.robot_body.empty()) r.fail(p + ".robot", "missing");
    e.human = motion::joint_index(e.human_joint);
    if (e.human < 0) r.fail(p + ".human", "'" + e.human_joint + "' is not an SMPL-X joint");
    for (int s = 0; s < 2; ++s) {
      const std::string key = s == 0 ? "stage1" : "stage2";
      if (!m.contains(key)) r.fail(p + "." + key, "missing");
      const auto w = r.nums(m[key], p + "." + key, 2);
      if (w[0] < 0 || w[1] < 0) r.fail(p + "." + key, "weights must be >= 0");
      e.pos_weight[s] = w[0];
      e.rot_weight[s] = w[1];
    }
    if (m.contains("pos_offset")) {
      const auto o = r.nums(m["pos_offset"], p + ".pos_offset", 3);
      e.pos_offset = {o[0], o[1], o[2]};
    }
    if (m.contains("rot_offset")) {
      const auto q = r.nums(m["rot_offset"], p + ".rot_offset", 4);
      e.rot_offset = {q[0], q[1], q[2], q[3]};
      const double n = e.rot_offset.norm();
      // The published offsets have 5 digits; they are unit to 1e-6, so normalising changes
      // nothing visible, but a typo (far from unit) is an error.
      if (std::abs(n - 1.0) > 1e-3) r.fail(p + ".rot_offset", "must be a unit quaternion (w x y z)");
      e.rot_offset /= n;
    }
    if (!scale.contains(e.human_joint)) {
      r.fail("scale", "no entry for matched human joint '" + e.human_joint + "'");
    }
    e.scale = r.positive(scale, e.human_joint, "scale." + e.human_joint, 1.0);
    if (e.human_joint == c.human_root) root_matched = true;
    c.match.push_back(e);
  }
  if (!root_matched) r.fail("match", "the human root '" + c.human_root + "' must be matched");
  if (!scale.contains(c.human_root)) r.fail("scale", "no entry for the human root");

  if (doc.contains("robot_frames")) {
    const json& fr = r.obj(doc, "robot_frames");
    for (auto it = fr.begin(); it != fr.end(); ++it) {
      if (it.key().rfind("_", 0) == 0) continue;  // comments
      const std::string p = "robot_frames." + it.key();
      if (!it.value().is_object()) r.fail(p, "must be an object {parent, pos}");
      RobotFrameDef d;
      d.name = it.key();
      d.parent = r.str(it.value(), "parent", p + ".parent", "");
      if (d.parent.empty()) r.fail(p + ".parent", "missing");
      if (it.value().contains("pos")) {
        const auto v = r.nums(it.value()["pos"], p + ".pos", 3);
        d.pos = {v[0], v[1], v[2]};
      }
      c.robot_frames.push_back(d);
    }
  }
  if (doc.contains("ik")) {
    const json& ik = r.obj(doc, "ik");
    c.ik.damping = r.nonneg(ik, "damping", "ik.damping", c.ik.damping);
    c.ik.lm_damping = r.nonneg(ik, "lm_damping", "ik.lm_damping", c.ik.lm_damping);
    c.ik.limit_gain = r.positive(ik, "limit_gain", "ik.limit_gain", c.ik.limit_gain);
    if (c.ik.limit_gain > 1.0) r.fail("ik.limit_gain", "must be in (0, 1]");
    c.ik.stop_tolerance = r.nonneg(ik, "stop_tolerance", "ik.stop_tolerance", c.ik.stop_tolerance);
    const double extra = r.nonneg(ik, "max_extra_solves", "ik.max_extra_solves", c.ik.max_extra_solves);
    if (extra != std::floor(extra) || extra > 1000) r.fail("ik.max_extra_solves", "must be an integer 0..1000");
    c.ik.max_extra_solves = static_cast<int>(extra);
    c.ik.velocity_limit = r.nonneg(ik, "velocity_limit", "ik.velocity_limit", 0.0);
    c.ik.velocity_dt = r.positive(ik, "velocity_dt", "ik.velocity_dt", c.ik.velocity_dt);
    const std::string base = r.str(ik, "first_frame_base", "ik.first_frame_base", "target");
    if (base != "target" && base != "nominal") r.fail("ik.first_frame_base", "must be \"target\" or \"nominal\"");
    c.ik.first_frame_base_at_target = base == "target";
    const std::string init = r.str(ik, "initial_qpos", "ik.initial_qpos", "zero");
    if (init != "zero" && init != "robot_initial_qpos") {
      r.fail("ik.initial_qpos", "must be \"zero\" or \"robot_initial_qpos\"");
    }
    c.ik.initial_qpos_gmr = init == "robot_initial_qpos";
  }
  if (doc.contains("ik_joint_limits")) {
    const json& lim = r.obj(doc, "ik_joint_limits");
    for (auto it = lim.begin(); it != lim.end(); ++it) {
      const auto v = r.nums(it.value(), "ik_joint_limits." + it.key(), 2);
      if (!(v[0] < v[1])) r.fail("ik_joint_limits." + it.key(), "lower must be below upper");
      c.ik_joint_limits.push_back({it.key(), {v[0], v[1]}});
    }
  }
  if (doc.contains("robot_initial_qpos")) c.robot_initial_qpos = r.joint_values(doc["robot_initial_qpos"], "robot_initial_qpos");

  if (doc.contains("output")) {
    const json& o = r.obj(doc, "output");
    OutputSettings& s = c.output;
    s.fps = r.positive(o, "fps", "output.fps", s.fps);
    if (o.contains("smoothing")) {
      const json& sm = r.obj(o, "smoothing");
      const std::string type = r.str(sm, "type", "output.smoothing.type", "gaussian");
      if (type == "none") s.smoothing = Smoothing::kNone;
      else if (type == "gaussian") s.smoothing = Smoothing::kGaussian;
      else if (type == "ema") s.smoothing = Smoothing::kEma;
      else r.fail("output.smoothing.type", "must be \"none\", \"gaussian\" or \"ema\"");
      s.sigma_frames = r.positive(sm, "sigma_frames", "output.smoothing.sigma_frames", s.sigma_frames);
      const double rad = r.nonneg(sm, "radius_frames", "output.smoothing.radius_frames", s.radius_frames);
      if (rad != std::floor(rad) || rad > 100) r.fail("output.smoothing.radius_frames", "must be an integer 0..100");
      s.radius_frames = static_cast<int>(rad);
      s.ema_alpha = r.positive(sm, "alpha", "output.smoothing.alpha", s.ema_alpha);
      if (s.ema_alpha > 1) r.fail("output.smoothing.alpha", "must be in (0, 1]");
    }
    if (o.contains("floor")) {
      const json& f = r.obj(o, "floor");
      s.floor = r.flag(f, "enabled", "output.floor.enabled", s.floor);
      s.floor_clearance = r.num(f, "clearance", "output.floor.clearance", 0.0);
      const std::string mode = r.str(f, "mode", "output.floor.mode", "per_frame");
      if (mode != "per_frame" && mode != "first_frame") r.fail("output.floor.mode", "must be \"per_frame\" or \"first_frame\"");
      s.floor_per_frame = mode == "per_frame";
      if (f.contains("feet")) {
        if (!f["feet"].is_array()) r.fail("output.floor.feet", "must be a list of body names");
        for (const json& b : f["feet"]) {
          if (!b.is_string()) r.fail("output.floor.feet", "must be a list of body names");
          s.feet.push_back(b.get<std::string>());
        }
      }
    }
    if (o.contains("velocity_clamp")) {
      const json& v = r.obj(o, "velocity_clamp");
      s.velocity_clamp = r.flag(v, "enabled", "output.velocity_clamp.enabled", s.velocity_clamp);
      s.velocity_fraction = r.positive(v, "fraction_of_limit", "output.velocity_clamp.fraction_of_limit", 1.0);
    }
    if (o.contains("transitions")) {
      const json& t = r.obj(o, "transitions");
      s.transitions = r.flag(t, "enabled", "output.transitions.enabled", s.transitions);
      s.transition_in_s = r.nonneg(t, "in_s", "output.transitions.in_s", s.transition_in_s);
      s.transition_out_s = r.nonneg(t, "out_s", "output.transitions.out_s", s.transition_out_s);
    }
    if (o.contains("standing_pose")) {
      const json& sp = o["standing_pose"];
      if (sp.is_string()) {
        if (sp.get<std::string>() != "g1_default") {
          r.fail("output.standing_pose", "must be \"g1_default\" or an object of joint name -> angle");
        }
        c.standing_pose_g1_default = true;
      } else {
        if (!sp.is_object()) r.fail("output.standing_pose", "must be \"g1_default\" or an object of joint name -> angle");
        c.standing_pose_g1_default = false;
        c.standing_pose = r.joint_values(sp, "output.standing_pose");
      }
    }
  }
  return c;
}

RetargetConfig load_config(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  json doc;
  try {
    doc = io::resolve_config(default_config_json(), file, overrides);
  } catch (const std::invalid_argument& e) {
    throw Error("--set", e.what());
  }
  return parse_config(doc, file.empty() ? std::string("<default retarget config>") : file.string());
}

BodyPoint resolve_body(const robot::RobotModel& model, const RetargetConfig& config, const std::string& name) {
  BodyPoint bp;
  bp.body = model.body_index(name);
  if (bp.body >= 0) return bp;
  for (const RobotFrameDef& d : config.robot_frames) {
    if (d.name != name) continue;
    bp.body = model.body_index(d.parent);
    if (bp.body >= 0) bp.offset = d.pos;
    return bp;
  }
  return bp;
}

double human_height(const RetargetConfig& config, const Eigen::VectorXd& betas) {
  if (config.height_override > 0) return config.height_override;
  const double b0 = betas.size() > 0 ? betas[0] : 0.0;
  return config.height_base + config.height_per_beta0 * b0;
}

Eigen::VectorXd standing_joints(const robot::RobotModel& model, const RetargetConfig& config) {
  if (config.standing_pose_g1_default) {
    try {
      return robot::g1_default_pose(model);
    } catch (const std::invalid_argument& e) {
      throw Error("robot '" + model.name + "'", std::string("output.standing_pose \"g1_default\": ") + e.what() +
                                                   "; give the standing pose as joint angles");
    }
  }
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nq());
  for (const auto& [name, v] : config.standing_pose) {
    const int j = model.joint_index(name);
    if (j < 0) {
      throw Error("robot '" + model.name + "'", "output.standing_pose names joint '" + name + "', which the robot has not");
    }
    q[j] = v;
  }
  return q;
}

}  // namespace sh::retarget
