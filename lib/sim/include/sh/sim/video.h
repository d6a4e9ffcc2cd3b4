// An MP4 of a simulation: MuJoCo 2.2.2's own renderer in an off-screen OSMesa context (no
// display, no GPU; stack-feasibility.md 4.1), frames encoded by OpenCV's VideoWriter (FFMPEG,
// H.264 'avc1', falling back to MPEG-4 'mp4v').
//
// The camera tracks the pelvis from the front-left. The file is written under a temporary name
// in the target's folder and renamed by finish(); destroyed unfinished, it leaves nothing.
// About 30 ms per 640 x 480 frame on this VM's llvmpipe, so a video run is close to real time.
#pragma once

#include <filesystem>
#include <memory>

#include "sh/sim/simulator.h"

namespace sh::sim {

class VideoRecorder {
 public:
  // Throws sh::Error naming the path if the folder does not exist or no encoder opens.
  VideoRecorder(const Simulator& sim, const std::filesystem::path& path, int width = 640, int height = 480,
                double fps = 25.0);
  ~VideoRecorder();
  VideoRecorder(const VideoRecorder&) = delete;
  VideoRecorder& operator=(const VideoRecorder&) = delete;

  double fps() const;
  void add_frame(const Simulator& sim);  // renders the current state
  int frames() const;
  void finish();  // closes the file and renames it onto the target

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sh::sim
