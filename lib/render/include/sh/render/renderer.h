// Off-screen OpenGL through OSMesa: a GL 3.3 core-profile context on Mesa's llvmpipe (CPU, no
// display, no GPU). One Renderer owns one context and its frame; use one per thread.
//
// A frame is drawn as: clear, the lit items (Lambert + Blinn-Phong, gamma 2) in one batched draw
// call, the floor with a procedural grid (behind the figures it fails the depth test early),
// then the planar projected shadows onto it (stencil, so overlaps darken once). Several
// viewports can be drawn into one frame (a grid of comparisons) before it is read.
// llvmpipe's thread count comes from LP_NUM_THREADS (default: the CPU count).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "sh/render/scene.h"

namespace sh::render {

// Pixels, top row first, 4 bytes per pixel in B, G, R, A order (OpenCV's BGRA).
struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> bgra;
  const uint8_t* pixel(int x, int y) const { return bgra.data() + 4 * (static_cast<size_t>(y) * width + x); }
};

// A rectangle of the frame in pixels, origin at the top-left.
struct Viewport {
  int x = 0, y = 0, width = 0, height = 0;
};

class Renderer {
 public:
  // Throws sh::Error("OSMesa", ...) if no context can be made.
  explicit Renderer(int width = 1280, int height = 720);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  int width() const;
  int height() const;
  // GL_RENDERER and GL_VERSION, e.g. "llvmpipe (LLVM 15.0.6, 256 bits); 4.5 (Core Profile) Mesa 22.3.6".
  std::string info() const;

  // Draws `scene` seen by `camera` into `viewport` (the whole frame if its size is 0), clearing
  // that rectangle to the scene's background first.
  void draw(const Scene& scene, const Camera& camera, Viewport viewport = {});
  // Waits for the drawing and returns the frame (valid until the next draw).
  const Image& finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// PNG (or any format OpenCV writes, by extension) without the alpha channel, written atomically.
// Throws sh::Error naming the path.
void write_image(const std::filesystem::path& path, const Image& image);

// Text drawn onto an image (OpenCV's Hershey font, dark with a light outline so it reads on any
// background). (x, y) is the baseline's left end; scale 1 is about 22 px high.
void draw_text(Image* image, const std::string& text, int x, int y, double scale = 0.8);
// Width in pixels of `text` at `scale`, for centring.
int text_width(const std::string& text, double scale = 0.8);

}  // namespace sh::render
