// BEAT2 smplxflame_30 npz files: one clip each, read into motion::Clip and written back with
// the exact keys and dtypes the peers' loaders (EMAGE, GestureLSM) expect.
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "sh/core/error.h"
#include "sh/datasets/beat2.h"
#include "sh/io/npy.h"

namespace sh::datasets {
namespace fs = std::filesystem;
namespace {

constexpr int kPoseDims = 165;      // 55 joints x axis-angle
constexpr int kBeat2Betas = 300;    // what BEAT2 stores per speaker
constexpr int kBeat2Exprs = 100;    // FLAME expression coefficients

std::string shape_text(const std::vector<int64_t>& shape) {
  std::ostringstream s;
  s << '(';
  for (size_t i = 0; i < shape.size(); ++i) s << (i ? ", " : "") << shape[i];
  if (shape.size() == 1) s << ',';
  s << ')';
  return s.str();
}

// Shape check with the expectation spelled out for the user ("(T, 165)"); -1 matches any extent.
void require_shape(const io::NpyArray& a, const std::vector<int64_t>& want, const std::string& expected,
                   const std::string& where, const std::string& key) {
  bool ok = a.shape.size() == want.size();
  for (size_t i = 0; ok && i < want.size(); ++i) ok = want[i] < 0 || a.shape[i] == want[i];
  if (!ok) throw Error(where, "array '" + key + "' has shape " + shape_text(a.shape) + ", expected " + expected);
}

void require_numeric(const io::NpyArray& a, const std::string& where, const std::string& key) {
  if (a.dtype == io::DType::kUnicode) {
    throw Error(where, "array '" + key + "' holds text, expected numbers");
  }
}

// The first non-finite value of a T x D matrix, reported by frame (row), which is what a user
// needs to find the bad stretch of a capture.
void require_finite(const motion::RowMatrixXd& m, const std::string& where, const std::string& key) {
  const double* p = m.data();
  const Eigen::Index n = m.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!std::isfinite(p[i])) {
      const Eigen::Index frame = m.cols() > 0 ? i / m.cols() : 0;
      throw Error(where, "'" + key + "' has " + (std::isnan(p[i]) ? "NaN" : "an infinite value") +
                             " at frame " + std::to_string(frame));
    }
  }
}

// BEAT2 writes 'mocap_frame_rate'; AMASS SMPL+H files use 'mocap_framerate'.
double read_frame_rate(const io::NpzFile& npz, const std::string& where) {
  const char* key = npz.has("mocap_frame_rate") ? "mocap_frame_rate"
                    : npz.has("mocap_framerate") ? "mocap_framerate"
                                                 : nullptr;
  if (!key) throw Error(where, "missing array 'mocap_frame_rate' (or 'mocap_framerate')");
  const io::NpyArray& a = npz.at(key);
  require_numeric(a, where, key);
  if (a.size() != 1) {
    throw Error(where, std::string("array '") + key + "' has shape " + shape_text(a.shape) +
                           ", expected a scalar");
  }
  const double fps = a.to_scalar();
  if (!std::isfinite(fps) || fps <= 0) {
    std::ostringstream s;
    s << '\'' << key << "' is " << fps << ", expected a frame rate > 0";
    throw Error(where, s.str());
  }
  return fps;
}

std::string read_text(const io::NpzFile& npz, const std::string& key, const std::string& fallback,
                      const std::string& where) {
  if (!npz.has(key)) return fallback;
  const io::NpyArray& a = npz.at(key);
  if (a.dtype != io::DType::kUnicode) throw Error(where, "array '" + key + "' is not a string");
  return a.to_string();
}

// Where the clip's audio sits in either layout: beside the npz, or in ../wave16k/.
std::string find_audio(const fs::path& npz) {
  const std::string wav = npz.stem().string() + ".wav";
  for (const fs::path& p : {npz.parent_path() / wav, npz.parent_path().parent_path() / "wave16k" / wav}) {
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) return p.string();
  }
  return "";
}

}  // namespace

motion::Clip read_beat2_npz(const fs::path& path) {
  const std::string where = path.string();
  const io::NpzFile npz = io::read_npz(path);  // missing, empty or truncated files throw here

  const io::NpyArray& poses = npz.at("poses");
  require_numeric(poses, where, "poses");
  require_shape(poses, {-1, kPoseDims}, "(T, 165)", where, "poses");
  const int64_t T = poses.shape[0];
  if (T == 0) throw Error(where, "array 'poses' has 0 frames");

  const io::NpyArray& trans = npz.at("trans");
  require_numeric(trans, where, "trans");
  const std::string frames_of_poses = " with T = " + std::to_string(T) + " (the frames of 'poses')";
  require_shape(trans, {T, 3}, "(T, 3)" + frames_of_poses, where, "trans");

  const io::NpyArray& betas = npz.at("betas");
  require_numeric(betas, where, "betas");
  require_shape(betas, {-1}, "(N,)", where, "betas");

  motion::Clip clip;
  clip.id = path.stem().string();
  clip.fps = read_frame_rate(npz, where);
  clip.poses = poses.to_matrix();
  require_finite(clip.poses, where, "poses");
  clip.trans = trans.to_matrix();
  require_finite(clip.trans, where, "trans");
  const std::vector<double> b = betas.to_doubles();
  clip.betas = Eigen::Map<const Eigen::VectorXd>(b.data(), static_cast<Eigen::Index>(b.size()));
  if (!clip.betas.allFinite()) throw Error(where, "'betas' has a non-finite value");

  if (npz.has("expressions")) {
    const io::NpyArray& ex = npz.at("expressions");
    require_numeric(ex, where, "expressions");
    require_shape(ex, {T, -1}, "(T, E)" + frames_of_poses, where, "expressions");
    clip.expressions = ex.to_matrix();
    require_finite(clip.expressions, where, "expressions");
  }
  clip.gender = read_text(npz, "gender", clip.gender, where);
  clip.model = read_text(npz, "model", clip.model, where);

  if (auto name = parse_beat2_name(clip.id)) {
    clip.speaker = name->speaker;
    clip.speaker_name = name->speaker_name;
    clip.emotion = name->emotion;
  }
  clip.audio_path = find_audio(path);
  return clip;
}

void write_beat2_npz(const fs::path& path, const motion::Clip& clip) {
  const std::string where = path.string();
  const Eigen::Index T = clip.poses.rows();
  if (T == 0) throw Error(where, "clip has no frames");
  if (clip.poses.cols() != kPoseDims) {
    throw Error(where, "clip poses have " + std::to_string(clip.poses.cols()) +
                           " columns, expected 165 (55 joints x axis-angle)");
  }
  if (clip.trans.rows() != T || clip.trans.cols() != 3) {
    throw Error(where, "clip trans is " + std::to_string(clip.trans.rows()) + " x " +
                           std::to_string(clip.trans.cols()) + ", expected " + std::to_string(T) +
                           " x 3");
  }
  if (clip.expressions.size() > 0 && clip.expressions.rows() != T) {
    throw Error(where, "clip expressions have " + std::to_string(clip.expressions.rows()) +
                           " frames, poses have " + std::to_string(T));
  }
  // mocap_frame_rate is int32 in BEAT2; a fractional rate would be silently changed.
  if (!(clip.fps > 0) || std::abs(clip.fps - std::round(clip.fps)) > 1e-9) {
    std::ostringstream s;
    s << "frame rate " << clip.fps << " is not a whole number > 0 (BEAT2 stores it as int32)";
    throw Error(where, s.str());
  }
  require_finite(clip.poses, where, "poses");
  require_finite(clip.trans, where, "trans");

  io::NpzMembers m;
  m["poses"] = io::make_array(clip.poses, io::DType::kF4);
  m["trans"] = io::make_array(clip.trans, io::DType::kF8);
  if (clip.betas.size() > 0) {
    m["betas"] = io::make_vector(std::vector<double>(clip.betas.data(), clip.betas.data() + clip.betas.size()),
                                 io::DType::kF4);
  } else {
    m["betas"] = io::make_vector(std::vector<double>(kBeat2Betas, 0.0), io::DType::kF4);
  }
  if (clip.expressions.size() > 0) {
    m["expressions"] = io::make_array(clip.expressions, io::DType::kF8);
  } else {
    m["expressions"] = io::make_array(motion::RowMatrixXd::Zero(T, kBeat2Exprs), io::DType::kF8);
  }
  m["model"] = io::make_string(clip.model);
  m["gender"] = io::make_string(clip.gender);
  m["mocap_frame_rate"] = io::make_scalar(std::round(clip.fps), io::DType::kI4);
  // BEAT2's files are np.savez (stored members); keep that so sizes and load times match.
  io::write_npz(path, m, /*compressed=*/false);
}

}  // namespace sh::datasets
