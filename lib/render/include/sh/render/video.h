// Comparison frames and videos: one or more cells side by side, each showing a human clip
// and/or its robot motion (the human left, the robot right, both on one floor), with a label
// per cell and a time code; H.264 MP4 through the ffmpeg program with the speech muxed in.
//
// Timing: video frame k is at t = k / fps. The human frame shown is the nearest one
// (round(t * clip.fps)); the robot pose is interpolated between its frames (joints and root
// position linearly, root rotation by slerp). A cell that ends early holds its last frame.
// Figures are moved so their first frame's pelvis stands at the centre of their slot; the
// motion keeps its own travel from there. The camera is fixed for the whole video.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "sh/motion/clip.h"
#include "sh/render/figures.h"
#include "sh/render/renderer.h"
#include "sh/retarget/retargeter.h"

namespace sh::render {

struct Cell {
  std::string label;                              // drawn at the top of the cell, may be empty
  const motion::Clip* human = nullptr;            // not owned; may be null
  const retarget::RobotMotion* robot = nullptr;   // not owned; may be null (hardware order)
};

struct FrameOptions {
  int width = 1280, height = 720;
  View view = View::kFront;
  bool shadows = true;
  bool floor = true;
  bool time_code = true;   // "mm:ss.ss  frame k / n" at the bottom left
  double fps = 30.0;       // video rate (the time code and the frame count)
  double slot_spacing_m = 1.1;  // distance between the human and the robot in a cell
  double max_duration_s = 0;    // > 0: the video stops there (previews); 0: the longest cell
  int grid_cols = 0;            // > 0: cells per row (rows as needed); 0: the default layout
};

// Lays the cells out in a grid (grid_cols per row, or by default one row up to 4 cells, then rows
// of ceil(sqrt(n))), keeps a
// renderer and the per-figure state, renders frame k.
class Compositor {
 public:
  // The figures must outlive the compositor. Throws sh::Error("cells", ...) when there are no
  // cells or a cell has neither a human nor a robot, or a robot motion does not fit the figure.
  Compositor(const HumanFigure& human, const RobotFigure& robot, std::vector<Cell> cells,
             const FrameOptions& options = {});
  ~Compositor();
  Compositor(const Compositor&) = delete;
  Compositor& operator=(const Compositor&) = delete;

  int frames() const;        // ceil(longest cell duration * fps), at least 1
  double duration_s() const;
  const FrameOptions& options() const;
  const Renderer& renderer() const;
  // Renders video frame k (0 <= k < frames(); later k hold the last frame).
  const Image& render(int k);
  // The scene and camera of one cell at time t (for tests and custom drawing).
  Scene cell_scene(int cell, double t);
  Camera cell_camera(int cell) const;
  Viewport cell_viewport(int cell) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Raw BGRA frames piped to an ffmpeg subprocess: libx264, yuv420p, +faststart; the audio (any
// WAV ffmpeg reads) encoded as AAC. Both streams keep their own length. Written under a
// temporary name beside `path` and renamed by finish(); destroyed unfinished, nothing is left.
// Making a writer sets SIGPIPE to ignored for the process, so a dead ffmpeg is an error from
// add() (with ffmpeg's log) rather than the end of the program.
struct EncoderOptions {
  double fps = 30.0;
  std::filesystem::path audio;  // empty: no audio stream
  int crf = 20;
  std::string preset = "veryfast";
  std::string ffmpeg = "ffmpeg";  // program name or path
};

class VideoWriter {
 public:
  // Throws sh::Error naming the path when the folder is missing, the audio file is missing,
  // or ffmpeg cannot be started.
  VideoWriter(const std::filesystem::path& path, int width, int height, const EncoderOptions& options = {});
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  void add(const Image& frame);  // must be width x height; throws sh::Error if ffmpeg died
  int frames() const;
  // Closes the pipe, waits for ffmpeg, renames the file onto `path`. sh::Error with the end of
  // ffmpeg's log if it failed.
  void finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct VideoStats {
  int frames = 0;
  double duration_s = 0;
  double wall_s = 0;
  double render_s = 0;       // time in Compositor::render
  double frames_per_s = 0;   // frames / wall_s (rendering + encoding)
  bool audio = false;
};

// The whole video: every frame of the compositor into `path` (.mp4). progress(done, total,
// frames_per_s) after each frame when given.
VideoStats render_video(Compositor& compositor, const std::filesystem::path& path,
                        const EncoderOptions& encoder = {},
                        const std::function<void(int, int, double)>& progress = {});

// The one call for the demo: human and robot side by side (one cell, no label) at 1280 x 720
// and 30 fps, speech muxed in when `audio` is given. Figures: `body` as a skinned mesh, the
// robot as capsules (or its meshes when the model's visual files are found).
VideoStats render_side_by_side(const body::BodyModel& body, const motion::Clip& human,
                               const robot::RobotModel& robot, const retarget::RobotMotion& robot_motion,
                               const std::filesystem::path& audio, const std::filesystem::path& path,
                               const FrameOptions& options = {},
                               const std::function<void(int, int, double)>& progress = {});

}  // namespace sh::render
