#include "test_refs.h"

#include <cmath>

#include "sh/body/model.h"
#include "sh/datasets/beat2.h"
#include "sh/io/npy.h"
#include "sh/retarget/config.h"
#include "sh/retarget/output.h"
#include "sh/retarget/retargeter.h"
#include "sh/robot/g1.h"

namespace sh::control::testing {

ReferenceMotion arm_motion(const JointGains& gains, double seconds, double amp, double fps) {
  const int T = static_cast<int>(seconds * fps);
  const int n = static_cast<int>(gains.default_q.size());
  ReferenceMotion m;
  m.fps = fps;
  m.dof_pos.resize(T, n);
  m.dof_vel.resize(T, n);
  m.root_pos = motion::RowMatrixXd::Zero(T, 3);
  m.root_pos.col(2).setConstant(0.76);
  m.root_rot = motion::RowMatrixXd::Zero(T, 4);
  m.root_rot.col(0).setOnes();
  for (int t = 0; t < T; ++t) {
    const double time = t / fps;
    for (int j = 0; j < n; ++j) {
      double a = 0, f = 0;
      if (gains.group[j] == JointGroup::kArms) {
        a = amp * (j % 7 == 5 || j % 7 == 6 ? 0.5 : 1.0);
        f = 0.3 + 0.07 * (j % 8);
      } else if (gains.group[j] == JointGroup::kWaist && j == 12) {
        a = 0.15;
        f = 0.25;
      }
      const double w = 2 * M_PI * f, ph = 0.7 * j;
      // Starts at zero offset so the clip begins at the standing pose.
      m.dof_pos(t, j) = gains.default_q[j] + a * (std::sin(w * time + ph) - std::sin(ph));
      m.dof_vel(t, j) = a * w * std::cos(w * time + ph);
    }
  }
  return m;
}

void write_reference(const std::filesystem::path& path, const ReferenceMotion& m, const robot::RobotModel& model,
                     const std::vector<int>& column_to_joint) {
  const int n = model.nq();
  std::vector<int> order = column_to_joint;
  if (order.empty())
    for (int j = 0; j < n; ++j) order.push_back(j);
  motion::RowMatrixXd pos(m.frames(), n), vel(m.frames(), n);
  std::vector<std::string> names;
  for (int c = 0; c < n; ++c) {
    pos.col(c) = m.dof_pos.col(order[c]);
    vel.col(c) = m.dof_vel.col(order[c]);
    names.push_back(model.joints[order[c]].name);
  }
  io::NpzMembers z;
  z["fps"] = io::make_scalar(m.fps, io::DType::kF8);
  z["root_pos"] = io::make_array(m.root_pos, io::DType::kF8);
  z["root_rot"] = io::make_array(m.root_rot, io::DType::kF8);
  z["dof_pos"] = io::make_array(pos, io::DType::kF8);
  z["dof_vel"] = io::make_array(vel, io::DType::kF8);
  // <U strings: one array of names.
  io::NpyArray arr;
  arr.dtype = io::DType::kUnicode;
  std::size_t len = 0;
  for (const auto& s : names) len = std::max(len, s.size());
  arr.item_size = static_cast<int>(4 * len);
  arr.shape = {n};
  arr.data.assign(static_cast<std::size_t>(n) * arr.item_size, 0);
  for (int c = 0; c < n; ++c)
    for (std::size_t k = 0; k < names[c].size(); ++k) arr.data[c * arr.item_size + 4 * k] = static_cast<uint8_t>(names[c][k]);
  z["joint_names"] = arr;
  io::write_npz(path, z);
}

ReferenceMotion retargeted_beat2(const std::filesystem::path& clip_path, const std::filesystem::path& dir) {
  const robot::RobotModel& model = robot::g1_model();
  const motion::Clip clip = datasets::read_beat2_npz(clip_path);
  const body::BodyModel body = body::load_body("");
  const retarget::RetargetConfig config = retarget::load_config();
  const retarget::ClipResult res =
      retarget::retarget_clip(model, body, clip.betas, clip.poses, clip.trans, clip.fps, config, 128);
  retarget::write_motion_npz(dir / "clip.npz", res.motion, model);
  return read_reference_npz(dir / "clip.npz", model);
}

}  // namespace sh::control::testing
