// Comparison frames (Compositor) and the ffmpeg video writer (video.h).
#include "sh/render/video.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>

#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/io/wav.h"
#include "sh/motion/rotation.h"

extern char** environ;

namespace sh::render {
namespace fs = std::filesystem;
namespace {

double cell_duration(const Cell& c) {
  double d = 0;
  if (c.human && c.human->frames() > 0) d = std::max(d, c.human->frames() / c.human->fps);
  if (c.robot && c.robot->size() > 0) d = std::max(d, c.robot->size() / c.robot->fps);
  return d;
}

struct RobotSample {
  Eigen::Vector3d pos;
  robot::Quat quat;
  Eigen::VectorXd q;
};

RobotSample sample_robot(const retarget::RobotMotion& m, double t) {
  const int T = m.size();
  const double f = std::clamp(t * m.fps, 0.0, double(T - 1));
  const int i0 = static_cast<int>(std::floor(f)), i1 = std::min(i0 + 1, T - 1);
  const double a = f - i0;
  const auto& A = m.frames[i0];
  const auto& B = m.frames[i1];
  return {(1 - a) * A.root_pos + a * B.root_pos, motion::quat_slerp(A.root_rot, B.root_rot, a),
          (1 - a) * A.dof_pos + a * B.dof_pos};
}

std::string tail_of_file(const fs::path& p, size_t max_chars = 1500) {
  std::string s;
  try {
    s = read_file(p);
  } catch (const std::exception&) {
    return "";
  }
  if (s.size() > max_chars) s = "..." + s.substr(s.size() - max_chars);
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Compositor

struct Compositor::Impl {
  const HumanFigure* human;
  const RobotFigure* robot;
  std::vector<Cell> cells;
  FrameOptions options;
  std::unique_ptr<Renderer> renderer;
  int cols = 1, rows = 1, frames = 1;
  double duration = 0;
  struct PerCell {
    HumanState human_state;
    std::optional<robot::RobotData> robot_data;
    Eigen::Affine3d human_place = Eigen::Affine3d::Identity();
    Eigen::Affine3d robot_place = Eigen::Affine3d::Identity();
    Camera camera;
    Viewport viewport;
  };
  std::vector<PerCell> per;
  Image out;
};

Compositor::Compositor(const HumanFigure& human, const RobotFigure& robot, std::vector<Cell> cells,
                       const FrameOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& c = *impl_;
  c.human = &human;
  c.robot = &robot;
  c.cells = std::move(cells);
  c.options = options;
  if (c.cells.empty()) throw Error("cells", "nothing to render (no cells)");
  if (!(options.fps > 0)) throw Error("fps", "must be > 0");
  for (size_t i = 0; i < c.cells.size(); ++i) {
    const Cell& cell = c.cells[i];
    const std::string where = "cell " + std::to_string(i) + (cell.label.empty() ? "" : " (" + cell.label + ")");
    if (!cell.human && !cell.robot) throw Error(where, "has neither a human clip nor a robot motion");
    if (cell.human && (cell.human->frames() == 0 || !(cell.human->fps > 0)))
      throw Error(where, "the human clip is empty or has no frame rate");
    if (cell.human && !human.model) throw Error(where, "no body model for the human");
    if (cell.robot) {
      if (cell.robot->size() == 0 || !(cell.robot->fps > 0)) throw Error(where, "the robot motion is empty or has no frame rate");
      if (!robot.model) throw Error(where, "no robot model for the robot motion");
      for (const auto& f : cell.robot->frames) {
        if (f.dof_pos.size() != robot.model->nq())
          throw Error(where, "robot frames have " + std::to_string(f.dof_pos.size()) + " joints, the model " +
                                 std::to_string(robot.model->nq()));
      }
    }
    c.duration = std::max(c.duration, cell_duration(cell));
  }
  if (options.max_duration_s > 0) c.duration = std::min(c.duration, options.max_duration_s);
  c.frames = std::max(1, static_cast<int>(std::ceil(c.duration * options.fps - 1e-6)));
  const int n = static_cast<int>(c.cells.size());
  if (options.grid_cols < 0) throw Error("grid", "cells per row must be > 0");
  c.cols = options.grid_cols > 0 ? std::min(options.grid_cols, n)
           : n <= 4              ? n
                                 : static_cast<int>(std::ceil(std::sqrt(double(n))));
  c.rows = (n + c.cols - 1) / c.cols;
  c.renderer = std::make_unique<Renderer>(options.width, options.height);
  c.out.width = options.width;
  c.out.height = options.height;
  c.per.resize(c.cells.size());

  const Eigen::Matrix3d R = robot_to_render();
  for (int i = 0; i < n; ++i) {
    const Cell& cell = c.cells[i];
    Impl::PerCell& p = c.per[i];
    const int row = i / c.cols, col = i % c.cols;
    p.viewport.x = col * options.width / c.cols;
    p.viewport.width = (col + 1) * options.width / c.cols - p.viewport.x;
    p.viewport.y = row * options.height / c.rows;
    p.viewport.height = (row + 1) * options.height / c.rows - p.viewport.y;
    const double half = options.slot_spacing_m / 2;
    const double human_x = cell.robot ? -half : 0.0, robot_x = cell.human ? half : 0.0;
    Eigen::AlignedBox3f box;
    if (cell.human) {
      // Pelvis of the first frame over the slot centre; the travel of the root from there is
      // the clip's own.
      body::BodyState s;
      const Eigen::VectorXd pose0 = cell.human->poses.row(0).transpose();
      const Eigen::Vector3d trans0 = cell.human->trans.row(0).transpose();
      body::forward_kinematics(*human.model, cell.human->betas, pose0, trans0, &s);
      const Eigen::Vector3d p0 = s.joints.row(0).transpose();
      p.human_place = Eigen::Translation3d(human_x - p0.x(), 0, -p0.z());
      // The box: the figure's height (raised hands included) around the pelvis' path.
      for (int k = 0; k < cell.human->frames(); ++k) {
        const Eigen::Vector3d d = cell.human->trans.row(k).transpose() - trans0;
        box.extend(Vec3f(float(human_x + d.x()), 0, float(d.z())));
      }
      const double top = std::max(1.9, s.joints.col(1).maxCoeff() + 0.25);
      box.extend(Vec3f(float(human_x - 0.45), 0.0f, -0.3f));
      box.extend(Vec3f(float(human_x + 0.45), float(top), 0.3f));
    }
    if (cell.robot) {
      p.robot_data = robot::make_data(*robot.model);
      const Eigen::Vector3d r0 = R * cell.robot->frames[0].root_pos;
      p.robot_place = Eigen::Translation3d(robot_x - r0.x(), 0, -r0.z());
      for (const auto& f : cell.robot->frames) {
        const Eigen::Vector3d d = R * f.root_pos - r0;
        box.extend(Vec3f(float(robot_x + d.x()), 0, float(d.z())));
      }
      box.extend(Vec3f(float(robot_x - 0.4), 0.0f, -0.3f));
      box.extend(Vec3f(float(robot_x + 0.4), 1.45f, 0.3f));
    }
    p.camera = frame_camera(options.view, box, float(p.viewport.width) / float(p.viewport.height));
  }
}

Compositor::~Compositor() = default;

int Compositor::frames() const { return impl_->frames; }
double Compositor::duration_s() const { return impl_->duration; }
const FrameOptions& Compositor::options() const { return impl_->options; }
const Renderer& Compositor::renderer() const { return *impl_->renderer; }
Camera Compositor::cell_camera(int cell) const { return impl_->per.at(cell).camera; }
Viewport Compositor::cell_viewport(int cell) const { return impl_->per.at(cell).viewport; }

Scene Compositor::cell_scene(int i, double t) {
  Impl& c = *impl_;
  const Cell& cell = c.cells.at(i);
  Impl::PerCell& p = c.per[i];
  Scene scene;
  scene.shadows = c.options.shadows;
  scene.floor.visible = c.options.floor;
  if (cell.human) {
    const motion::Clip& clip = *cell.human;
    const int k = std::clamp(static_cast<int>(std::lround(t * clip.fps)), 0, clip.frames() - 1);
    const Eigen::VectorXd pose = clip.poses.row(k).transpose();
    const Eigen::Vector3d trans = clip.trans.row(k).transpose();
    Eigen::VectorXd expr;
    if (clip.expressions.rows() == clip.frames()) expr = clip.expressions.row(k).transpose();
    add_human(*c.human, clip.betas, expr, pose, trans, p.human_place, &p.human_state, &scene);
  }
  if (cell.robot) {
    const RobotSample s = sample_robot(*cell.robot, t);
    add_robot(*c.robot, s.pos, s.quat, s.q, p.robot_place, &*p.robot_data, &scene);
  }
  return scene;
}

const Image& Compositor::render(int k) {
  Impl& c = *impl_;
  k = std::clamp(k, 0, c.frames - 1);
  const double t = k / c.options.fps;
  for (size_t i = 0; i < c.cells.size(); ++i) {
    const Scene scene = cell_scene(static_cast<int>(i), t);
    c.renderer->draw(scene, c.per[i].camera, c.per[i].viewport);
  }
  const Image& frame = c.renderer->finish();
  c.out.bgra = frame.bgra;  // text goes on a copy: the GL frame is the renderer's
  const double scale = 0.8 * c.options.height / 720.0;
  for (size_t i = 0; i < c.cells.size(); ++i) {
    const std::string& label = c.cells[i].label;
    if (label.empty()) continue;
    const Viewport& vp = c.per[i].viewport;
    const int w = text_width(label, scale);
    draw_text(&c.out, label, vp.x + std::max(4, (vp.width - w) / 2), vp.y + static_cast<int>(34 * scale / 0.8), scale);
  }
  if (c.options.time_code) {
    char buf[96];
    const int minutes = static_cast<int>(t / 60);
    std::snprintf(buf, sizeof buf, "%02d:%05.2f  frame %d / %d", minutes, t - 60 * minutes, k + 1, c.frames);
    draw_text(&c.out, buf, static_cast<int>(12 * scale / 0.8), c.options.height - static_cast<int>(14 * scale / 0.8),
              0.75 * scale);
  }
  return c.out;
}

// ---------------------------------------------------------------------------------------------
// VideoWriter

struct VideoWriter::Impl {
  fs::path target, log;
  std::unique_ptr<AtomicFile> file;
  int width = 0, height = 0;
  pid_t pid = -1;
  int fd = -1;
  int frames = 0;
  bool finished = false;

  std::string ffmpeg_log() const {
    const std::string t = tail_of_file(log);
    return t.empty() ? "" : ": " + t;
  }
  int wait_child() {
    int status = 0;
    if (pid > 0) {
      while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
      }
      pid = -1;
    }
    return status;
  }
};

VideoWriter::VideoWriter(const fs::path& path, int width, int height, const EncoderOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& v = *impl_;
  v.target = path;
  v.width = width;
  v.height = height;
  const fs::path dir = fs::absolute(path).parent_path();
  if (!fs::is_directory(dir)) throw Error(path.string(), "the video's folder does not exist");
  if (width <= 0 || height <= 0 || width % 2 || height % 2)
    throw Error(path.string(), "width and height must be positive and even (H.264, yuv420p)");
  if (!(options.fps > 0)) throw Error(path.string(), "the frame rate must be > 0");
  if (!options.audio.empty()) io::probe_wav(options.audio);  // sh::Error naming the audio file
  v.file = std::make_unique<AtomicFile>(path);
  v.log = dir / ("." + path.filename().string() + ".ffmpeg-" + std::to_string(::getpid()) + ".log");

  char size[32], rate[32], crf[16];
  std::snprintf(size, sizeof size, "%dx%d", width, height);
  std::snprintf(rate, sizeof rate, "%.6g", options.fps);
  std::snprintf(crf, sizeof crf, "%d", options.crf);
  std::vector<std::string> args = {options.ffmpeg, "-hide_banner", "-nostdin", "-loglevel", "error", "-y",
                                   "-f", "rawvideo", "-pix_fmt", "bgra", "-s", size, "-r", rate, "-i", "pipe:0"};
  if (!options.audio.empty()) {
    args.insert(args.end(), {"-i", options.audio.string(), "-map", "0:v:0", "-map", "1:a:0"});
  }
  args.insert(args.end(), {"-c:v", "libx264", "-preset", options.preset, "-crf", crf, "-pix_fmt", "yuv420p",
                           "-movflags", "+faststart"});
  if (!options.audio.empty()) args.insert(args.end(), {"-c:a", "aac", "-b:a", "128k"});
  args.insert(args.end(), {"-f", "mp4", v.file->temp_path().string()});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) throw Error(path.string(), std::string("cannot make a pipe: ") + std::strerror(errno));
  // A write to a pipe whose reader died raises SIGPIPE, which would kill the whole program
  // instead of letting add() report ffmpeg's error: ignore it (write then fails with EPIPE).
  struct sigaction ignore {};
  ignore.sa_handler = SIG_IGN;
  sigaction(SIGPIPE, &ignore, nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[0], 0);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, v.log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  const int rc = posix_spawnp(&v.pid, options.ffmpeg.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(fds[0]);
  if (rc != 0) {
    close(fds[1]);
    v.pid = -1;
    std::error_code ec;
    fs::remove(v.log, ec);
    throw Error(path.string(), "cannot start " + options.ffmpeg + " (Debian package ffmpeg): " + std::strerror(rc));
  }
  v.fd = fds[1];
}

VideoWriter::~VideoWriter() {
  Impl& v = *impl_;
  if (v.fd >= 0) close(v.fd);
  if (v.pid > 0) {
    if (!v.finished) kill(v.pid, SIGTERM);
    v.wait_child();
  }
  std::error_code ec;
  fs::remove(v.log, ec);
  // v.file removes the temporary video unless finish() committed it.
}

int VideoWriter::frames() const { return impl_->frames; }

void VideoWriter::add(const Image& frame) {
  Impl& v = *impl_;
  if (v.fd < 0) throw Error(v.target.string(), "the video is already finished");
  if (frame.width != v.width || frame.height != v.height)
    throw Error(v.target.string(), "frame of " + std::to_string(frame.width) + " x " + std::to_string(frame.height) +
                                       ", the video is " + std::to_string(v.width) + " x " + std::to_string(v.height));
  const uint8_t* p = frame.bgra.data();
  size_t left = frame.bgra.size();
  while (left > 0) {
    const ssize_t n = write(v.fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      close(v.fd);
      v.fd = -1;
      v.wait_child();
      throw Error(v.target.string(), std::string("ffmpeg stopped reading frames (") + std::strerror(err) + ")" +
                                         v.ffmpeg_log());
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  ++v.frames;
}

void VideoWriter::finish() {
  Impl& v = *impl_;
  if (v.finished) return;
  if (v.fd >= 0) {
    close(v.fd);
    v.fd = -1;
  }
  const int status = v.wait_child();
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw Error(v.target.string(), "ffmpeg failed" + v.ffmpeg_log());
  if (v.frames == 0) throw Error(v.target.string(), "no frames were written");
  v.file->commit();
  v.finished = true;
}

// ---------------------------------------------------------------------------------------------

VideoStats render_video(Compositor& compositor, const fs::path& path, const EncoderOptions& encoder,
                        const std::function<void(int, int, double)>& progress) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  EncoderOptions enc = encoder;
  enc.fps = compositor.options().fps;
  VideoWriter writer(path, compositor.options().width, compositor.options().height, enc);
  VideoStats s;
  const int n = compositor.frames();
  for (int k = 0; k < n; ++k) {
    const auto r0 = clock::now();
    const Image& frame = compositor.render(k);
    s.render_s += std::chrono::duration<double>(clock::now() - r0).count();
    writer.add(frame);
    if (progress) {
      const double wall = std::chrono::duration<double>(clock::now() - t0).count();
      progress(k + 1, n, wall > 0 ? (k + 1) / wall : 0.0);
    }
  }
  writer.finish();
  s.frames = n;
  s.duration_s = n / compositor.options().fps;
  s.wall_s = std::chrono::duration<double>(clock::now() - t0).count();
  s.frames_per_s = s.wall_s > 0 ? n / s.wall_s : 0;
  s.audio = !enc.audio.empty();
  return s;
}

VideoStats render_side_by_side(const body::BodyModel& body, const motion::Clip& human, const robot::RobotModel& robot,
                               const retarget::RobotMotion& robot_motion, const fs::path& audio, const fs::path& path,
                               const FrameOptions& options, const std::function<void(int, int, double)>& progress) {
  const HumanFigure hf = make_human_figure(body, HumanStyle::kMesh);
  const RobotFigure rf = make_robot_figure(robot);
  Compositor compositor(hf, rf, {Cell{"", &human, &robot_motion}}, options);
  EncoderOptions enc;
  enc.audio = audio;
  return render_video(compositor, path, enc, progress);
}

}  // namespace sh::render
