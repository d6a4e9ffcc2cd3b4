// Off-screen rendering of the simulation into an MP4 (video.h).
#include "sh/sim/video.h"

#include <GL/osmesa.h>
#include <mujoco/mujoco.h>
#include <unistd.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <atomic>
#include <vector>

#include "sh/core/error.h"

namespace sh::sim {

struct VideoRecorder::Impl {
  std::filesystem::path target, temp;
  int width = 0, height = 0;
  double fps = 25;
  OSMesaContext ctx = nullptr;
  std::vector<unsigned char> gl_buffer, rgb;
  mjvScene scene;
  mjvCamera camera;
  mjvOption option;
  mjrContext context;
  bool mj_ready = false;
  cv::VideoWriter writer;
  int frames = 0;
  bool finished = false;
};

VideoRecorder::VideoRecorder(const Simulator& sim, const std::filesystem::path& path, int width, int height, double fps)
    : impl_(std::make_unique<Impl>()) {
  Impl& v = *impl_;
  v.target = path;
  v.width = width;
  v.height = height;
  v.fps = fps;
  const std::filesystem::path dir = std::filesystem::absolute(path).parent_path();
  if (!std::filesystem::is_directory(dir)) throw sh::Error(path.string(), "the video's folder does not exist");
  static std::atomic<int> counter{0};
  // The extension stays .mp4: FFMPEG picks the container from it.
  v.temp = dir / ("." + path.stem().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                  std::to_string(counter++) + path.extension().string());
  // MuJoCo 2.2's renderer needs a compatibility-profile context: the legacy OSMesa call gives one.
  v.ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (!v.ctx) throw sh::Error(path.string(), "cannot create an OSMesa context for rendering");
  v.gl_buffer.resize(static_cast<std::size_t>(width) * height * 4);
  if (!OSMesaMakeCurrent(v.ctx, v.gl_buffer.data(), GL_UNSIGNED_BYTE, width, height)) {
    OSMesaDestroyContext(v.ctx);
    throw sh::Error(path.string(), "cannot make the OSMesa context current");
  }
  mjModel* m = sim.mj_model();
  m->vis.global.offwidth = width;
  m->vis.global.offheight = height;
  mjv_defaultScene(&v.scene);
  mjv_defaultCamera(&v.camera);
  mjv_defaultOption(&v.option);
  mjr_defaultContext(&v.context);
  mjv_makeScene(m, &v.scene, 2000);
  mjr_makeContext(m, &v.context, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &v.context);
  v.mj_ready = true;
  v.camera.type = mjCAMERA_TRACKING;
  v.camera.trackbodyid = 1;  // the pelvis (body 0 is the world)
  v.camera.distance = 2.8;
  v.camera.azimuth = 150;
  v.camera.elevation = -12;
  v.rgb.resize(static_cast<std::size_t>(width) * height * 3);
  for (const char* code : {"avc1", "mp4v"}) {
    v.writer.open(v.temp.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc(code[0], code[1], code[2], code[3]), fps,
                  cv::Size(width, height));
    if (v.writer.isOpened()) break;
  }
  if (!v.writer.isOpened()) throw sh::Error(path.string(), "no MP4 encoder could be opened (OpenCV FFMPEG)");
}

VideoRecorder::~VideoRecorder() {
  Impl& v = *impl_;
  if (v.writer.isOpened()) v.writer.release();
  if (!v.finished) {
    std::error_code ec;
    std::filesystem::remove(v.temp, ec);
  }
  if (v.mj_ready) {
    mjr_freeContext(&v.context);
    mjv_freeScene(&v.scene);
  }
  if (v.ctx) OSMesaDestroyContext(v.ctx);
}

double VideoRecorder::fps() const { return impl_->fps; }
int VideoRecorder::frames() const { return impl_->frames; }

void VideoRecorder::add_frame(const Simulator& sim) {
  Impl& v = *impl_;
  if (v.finished) throw std::logic_error("VideoRecorder: add_frame after finish");
  OSMesaMakeCurrent(v.ctx, v.gl_buffer.data(), GL_UNSIGNED_BYTE, v.width, v.height);
  mjModel* m = sim.mj_model();
  mjData* d = sim.mj_data();
  mj_kinematics(m, d);  // body poses of the current state (they lag one step after mj_step)
  mjv_updateScene(m, d, &v.option, nullptr, &v.camera, mjCAT_ALL, &v.scene);
  const mjrRect viewport = {0, 0, v.width, v.height};
  mjr_render(viewport, &v.scene, &v.context);
  mjr_readPixels(v.rgb.data(), nullptr, viewport, &v.context);
  cv::Mat rgb(v.height, v.width, CV_8UC3, v.rgb.data());
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  cv::flip(bgr, bgr, 0);  // OpenGL rows run bottom-up
  v.writer.write(bgr);
  ++v.frames;
}

void VideoRecorder::finish() {
  Impl& v = *impl_;
  if (v.finished) return;
  v.writer.release();
  std::filesystem::rename(v.temp, v.target);
  v.finished = true;
}

}  // namespace sh::sim
