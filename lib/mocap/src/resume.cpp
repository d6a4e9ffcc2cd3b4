// Resumable fits (resume.h).
#include "sh/mocap/resume.h"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/io/config.h"
#include "sh/io/npy.h"

namespace sh::mocap {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kWarmUp = 15;  // frames fitted before a block's first kept frame

motion::RowMatrixXd matrix_of(const io::NpzFile& npz, const std::string& key, int rows, int cols, const fs::path& path) {
  const motion::RowMatrixXd m = npz.at(key).to_matrix();
  if (m.rows() != rows || m.cols() != cols) {
    throw Error(path.string(), "array '" + key + "' is " + std::to_string(m.rows()) + " x " + std::to_string(m.cols()) +
                                   ", expected " + std::to_string(rows) + " x " + std::to_string(cols) +
                                   " (a block of another capture? remove the folder to start over)");
  }
  return m;
}

}  // namespace

SubjectFit fit_subject_resumable(const body::BodyModel& model, const MarkerLayout& layout,
                                 const io::MarkerTrajectories& markers, const FitOptions& options, const fs::path& dir) {
  const fs::path yaml = dir / "subject.yaml", meta = dir / "subject.json";
  if (fs::exists(yaml) && fs::exists(meta)) {
    SubjectFit s;
    s.layout = load_layout(yaml.string());
    const json j = io::read_config(meta);
    try {
      s.betas = Eigen::Map<const Eigen::VectorXd>(j.at("betas").get<std::vector<double>>().data(),
                                                  static_cast<Eigen::Index>(j.at("betas").size()));
      s.frames = j.at("frames").get<std::vector<int>>();
      s.rms_m = j.at("rms_m").get<double>();
      s.ignored_labels = j.at("ignored_labels").get<std::vector<std::string>>();
      if (j.at("capture_frames").get<int>() != markers.num_frames()) {
        throw Error(meta.string(), "was fitted on a capture of " + j.at("capture_frames").dump() + " frames, this one has " +
                                       std::to_string(markers.num_frames()) + " (remove the folder to start over)");
      }
    } catch (const json::exception& e) {
      throw Error(meta.string(), std::string("not a subject fit: ") + e.what());
    }
    return s;
  }
  SubjectFit s = fit_subject(model, layout, markers, options);
  fs::create_directories(dir);
  write_layout(yaml, s.layout);
  io::write_json(meta, {{"betas", std::vector<double>(s.betas.data(), s.betas.data() + s.betas.size())},
                        {"frames", s.frames},
                        {"rms_m", s.rms_m},
                        {"ignored_labels", s.ignored_labels},
                        {"capture_frames", markers.num_frames()}});
  return s;
}

FrameFits fit_frames_resumable(const body::BodyModel& model, const SubjectFit& subject,
                               const io::MarkerTrajectories& markers, const FitOptions& options,
                               const motion::RowMatrixXd* glove_hands, const fs::path& dir, int block_frames,
                               const std::function<void(int, int)>& progress, ResumeStats* stats) {
  if (block_frames < 2 * kWarmUp) throw std::invalid_argument("fit_frames_resumable: blocks of at least 30 frames");
  const int T = markers.num_frames();
  FrameFits out;
  out.poses = motion::RowMatrixXd::Zero(T, motion::kPoseDims);
  out.trans = motion::RowMatrixXd::Zero(T, 3);
  ResumeStats local_stats;
  ResumeStats& st = stats ? *stats : local_stats;
  double sq = 0.0;
  long count = 0;
  fs::create_directories(dir);
  for (int first = 0; first < T; first += block_frames) {
    const int end = std::min(T, first + block_frames);
    const fs::path block = dir / ("frames_" + std::to_string(first) + ".npz");
    motion::RowMatrixXd poses, trans, residual;
    std::vector<int> unfitted;
    if (fs::exists(block)) {
      const io::NpzFile npz = io::read_npz(block);
      poses = matrix_of(npz, "poses", end - first, motion::kPoseDims, block);
      trans = matrix_of(npz, "trans", end - first, 3, block);
      residual = npz.at("residual").to_matrix();
      if (residual.rows() != end - first) throw Error(block.string(), "array 'residual' has the wrong frame count");
      for (double u : npz.at("unfitted").to_doubles()) unfitted.push_back(first + static_cast<int>(u));
      out.seconds += npz.at("seconds").to_scalar();
      ++st.blocks_loaded;
    } else {
      const int begin = std::max(0, first - kWarmUp);
      motion::RowMatrixXd gloves;
      if (glove_hands) gloves = glove_hands->middleRows(begin, end - begin);
      const FrameFits f = fit_frames(model, subject, io::frames_of(markers, begin, end - begin), options, glove_hands ? &gloves : nullptr,
                                     [&](int done, int) {
                                       // The warm-up frames were counted with the block before.
                                       if (progress) progress(std::max(first, begin + done), T);
                                     });
      const int skip = first - begin;
      poses = f.poses.bottomRows(end - first);
      trans = f.trans.bottomRows(end - first);
      residual = f.residual.bottomRows(end - first);
      for (int u : f.unfitted_frames) {
        if (u >= skip) unfitted.push_back(begin + u);
      }
      out.seconds += f.seconds;
      out.marker_names = f.marker_names;
      io::NpzMembers m;
      m["poses"] = io::make_array(poses, io::DType::kF8);
      m["trans"] = io::make_array(trans, io::DType::kF8);
      m["residual"] = io::make_array(residual, io::DType::kF8);
      std::vector<double> u;
      for (int k : unfitted) u.push_back(k - first);
      m["unfitted"] = io::make_array(u, {static_cast<int64_t>(u.size())}, io::DType::kF8);
      m["seconds"] = io::make_scalar(f.seconds, io::DType::kF8);
      io::write_npz(block, m);
      ++st.blocks_fitted;
    }
    if (out.residual.size() == 0) out.residual = motion::RowMatrixXd::Constant(T, residual.cols(), std::nan(""));
    if (residual.cols() != out.residual.cols()) {
      throw Error(block.string(), "has " + std::to_string(residual.cols()) + " markers, the other blocks " +
                                      std::to_string(out.residual.cols()));
    }
    out.poses.middleRows(first, end - first) = poses;
    out.trans.middleRows(first, end - first) = trans;
    out.residual.middleRows(first, end - first) = residual;
    out.unfitted_frames.insert(out.unfitted_frames.end(), unfitted.begin(), unfitted.end());
    for (Eigen::Index i = 0; i < residual.size(); ++i) {
      const double d = residual.data()[i];
      if (!std::isnan(d)) sq += d * d, ++count;
    }
    if (progress) progress(end, T);
  }
  if (out.marker_names.empty()) {
    out.marker_names = match_markers(subject.layout, model, markers, options.min_markers, subject.betas).layout.names;
  }
  out.rms_m = count ? std::sqrt(sq / static_cast<double>(count)) : 0.0;
  return out;
}

}  // namespace sh::mocap
