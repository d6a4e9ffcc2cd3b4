// Deploy recordings (record.h).
#include "sh/deploy/record.h"

#include <cmath>

#include "sh/core/error.h"
#include "sh/deploy/deploy.h"
#include "sh/io/npy.h"

namespace sh::deploy {

namespace {

void append(std::vector<float>* v, const Eigen::VectorXd& x, int n) {
  for (int i = 0; i < n; ++i) v->push_back(i < x.size() ? static_cast<float>(x[i]) : 0.0f);
}

io::NpyArray array(const std::vector<float>& v, int64_t rows, int64_t cols) {
  std::vector<double> d(v.begin(), v.end());
  if (cols == 0) return io::make_array(d, {rows});
  return io::make_array(d, {rows, cols});
}

}  // namespace

Recorder::Recorder(const robot::RobotModel& model, double reserve_s, double hz) : n_(model.nq()) {
  for (const auto& j : model.joints) names_.push_back(j.name);
  const size_t rows = static_cast<size_t>(reserve_s * hz);
  time_.reserve(rows);
  ref_tick_.reserve(rows);
  tick_.reserve(rows);
  for (auto* v : {&phase_, &age_, &weight_, &sent_}) v->reserve(rows);
  for (auto* v : {&q_, &dq_, &tau_, &cq_, &cdq_, &ckp_, &ckd_, &ctau_, &rq_, &rdq_}) v->reserve(rows * n_);
  const size_t ticks = rows / 10 + 1;  // the control rate is a tenth of the writer's by default
  stream_tick_.reserve(ticks);
  stream_time_.reserve(ticks);
  for (auto* v : {&sq_, &sdq_}) v->reserve(ticks * n_);
  spos_.reserve(ticks * 3);
  srot_.reserve(ticks * 4);
}

void Recorder::add_stream_tick(long tick, double t, const control::RefFrame& target) {
  stream_tick_.push_back(static_cast<double>(tick));
  stream_time_.push_back(t);
  append(&sq_, target.q, n_);
  append(&sdq_, target.dq, n_);
  append(&spos_, target.root_pos, 3);
  append(&srot_, target.root_rot, 4);
}

void Recorder::add(double t, double state_age, Phase phase, const robot::LowState& s, const robot::MotorCommand& c,
                   const control::RefFrame& target, long target_tick, double w, bool sent) {
  ref_tick_.push_back(static_cast<double>(target_tick));
  time_.push_back(t);
  phase_.push_back(static_cast<float>(static_cast<int>(phase)));
  tick_.push_back(static_cast<double>(s.tick));
  age_.push_back(static_cast<float>(state_age));
  weight_.push_back(static_cast<float>(w));
  sent_.push_back(sent ? 1.0f : 0.0f);
  append(&q_, s.q, n_);
  append(&dq_, s.dq, n_);
  append(&tau_, s.tau_est, n_);
  append(&quat_, s.imu_quat, 4);
  append(&gyro_, s.imu_gyro, 3);
  append(&cq_, c.q, n_);
  append(&cdq_, c.dq, n_);
  append(&ckp_, c.kp, n_);
  append(&ckd_, c.kd, n_);
  append(&ctau_, c.tau, n_);
  append(&rq_, target.q, n_);
  append(&rdq_, target.dq, n_);
  append(&rpos_, target.root_pos, 3);
  append(&rrot_, target.root_rot, 4);
}

void Recorder::write(const std::filesystem::path& path) const {
  const int64_t T = size();
  io::NpzMembers m;
  m["time_s"] = io::make_array(time_, {T}, io::DType::kF8);
  m["phase"] = array(phase_, T, 0);
  m["state_tick"] = io::make_array(tick_, {T}, io::DType::kF8);
  m["state_age_s"] = array(age_, T, 0);
  m["arm_weight"] = array(weight_, T, 0);
  m["sent"] = array(sent_, T, 0);
  m["state_q"] = array(q_, T, n_);
  m["state_dq"] = array(dq_, T, n_);
  m["state_tau"] = array(tau_, T, n_);
  m["imu_quat"] = array(quat_, T, 4);
  m["imu_gyro"] = array(gyro_, T, 3);
  m["cmd_q"] = array(cq_, T, n_);
  m["cmd_dq"] = array(cdq_, T, n_);
  m["cmd_kp"] = array(ckp_, T, n_);
  m["cmd_kd"] = array(ckd_, T, n_);
  m["cmd_tau"] = array(ctau_, T, n_);
  m["ref_tick"] = io::make_array(ref_tick_, {T}, io::DType::kF8);
  m["ref_q"] = array(rq_, T, n_);
  m["ref_dq"] = array(rdq_, T, n_);
  m["ref_root_pos"] = array(rpos_, T, 3);
  m["ref_root_rot"] = array(rrot_, T, 4);
  const int64_t K = static_cast<int64_t>(stream_tick_.size());
  m["stream_tick"] = io::make_array(stream_tick_, {K}, io::DType::kF8);
  m["stream_time_s"] = io::make_array(stream_time_, {K}, io::DType::kF8);
  m["stream_q"] = array(sq_, K, n_);
  m["stream_dq"] = array(sdq_, K, n_);
  m["stream_root_pos"] = array(spos_, K, 3);
  m["stream_root_rot"] = array(srot_, K, 4);
  m["joint_names"] = io::make_string_array(names_);
  io::write_npz(path, m);
}

}  // namespace sh::deploy

namespace sh::deploy {

Recording read_recording(const std::filesystem::path& path) {
  const io::NpzFile f = io::read_npz(path);
  Recording r;
  r.joint_names = f.at("joint_names").to_strings();
  const int n = static_cast<int>(r.joint_names.size());
  r.time_s = f.at("time_s").to_doubles();
  const int64_t T = static_cast<int64_t>(r.time_s.size());
  for (double p : f.at("phase").to_doubles()) r.phase.push_back(static_cast<int>(p));
  const char* keys[] = {"cmd_q", "cmd_dq", "cmd_kp", "cmd_kd", "cmd_tau", "state_q", "ref_q", "ref_dq"};
  std::vector<motion::RowMatrixXd> m;
  for (const char* k : keys) {
    io::require_shape(f.at(k), {T, n}, path.string(), k);
    m.push_back(f.at(k).to_matrix());
    if (k[0] != 's' && !m.back().allFinite())
      throw Error(path.string(), std::string("array '") + k + "' holds non-finite values");
  }
  io::require_shape(f.at("ref_root_pos"), {T, 3}, path.string(), "ref_root_pos");
  io::require_shape(f.at("ref_root_rot"), {T, 4}, path.string(), "ref_root_rot");
  if (static_cast<int64_t>(r.phase.size()) != T) throw Error(path.string(), "'phase' and 'time_s' differ in length");
  for (int64_t t = 0; t < T; ++t) {
    robot::MotorCommand c;
    c.q = m[0].row(t).transpose();
    c.dq = m[1].row(t).transpose();
    c.kp = m[2].row(t).transpose();
    c.kd = m[3].row(t).transpose();
    c.tau = m[4].row(t).transpose();
    r.commands.push_back(std::move(c));
    r.state_q.push_back(m[5].row(t).transpose());
  }
  // The streamed references, as the control thread logged them: one frame per control tick.
  const int64_t K = static_cast<int64_t>(f.at("stream_tick").to_doubles().size());
  io::require_shape(f.at("stream_tick"), {K}, path.string(), "stream_tick");
  io::require_shape(f.at("stream_q"), {K, n}, path.string(), "stream_q");
  io::require_shape(f.at("stream_dq"), {K, n}, path.string(), "stream_dq");
  io::require_shape(f.at("stream_root_pos"), {K, 3}, path.string(), "stream_root_pos");
  io::require_shape(f.at("stream_root_rot"), {K, 4}, path.string(), "stream_root_rot");
  control::ReferenceMotion& ref = r.references;
  ref.fps = 50.0;
  ref.dof_pos = f.at("stream_q").to_matrix();
  ref.dof_vel = f.at("stream_dq").to_matrix();
  ref.root_pos = f.at("stream_root_pos").to_matrix();
  ref.root_rot = f.at("stream_root_rot").to_matrix();
  for (const char* k : {"stream_q", "stream_dq", "stream_root_pos", "stream_root_rot"})
    if (!f.at(k).to_matrix().allFinite())
      throw Error(path.string(), std::string("array '") + k + "' holds non-finite values");
  return r;
}

}  // namespace sh::deploy
