// OSMesa GL 3.3 core renderer (renderer.h).
#include "sh/render/renderer.h"

#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstddef>

#include "sh/core/error.h"
#include "sh/core/files.h"

namespace sh::render {
namespace {

const char* kLitVertex = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 a_material;  // rgb, specular
layout(location = 3) in float a_shininess;
uniform mat4 u_model;
uniform mat4 u_view_proj;
out vec3 v_world;
out vec3 v_normal;
out vec4 v_material;
out float v_shininess;
void main() {
  vec4 w = u_model * vec4(a_pos, 1.0);
  v_world = w.xyz;
  v_normal = a_normal;
  v_material = a_material;
  v_shininess = a_shininess;
  gl_Position = u_view_proj * w;
}
)";

// Key light (Lambert + Blinn-Phong), a hemisphere ambient (sky above, warm bounce below) and a
// faint camera-side fill so the silhouette separates from the background. Gamma 2 (sqrt) out:
// on llvmpipe three pow() per pixel cost more than the rest of the shading.
const char* kLitFragment = R"(#version 330 core
in vec3 v_world;
in vec3 v_normal;
in vec4 v_material;
in float v_shininess;
uniform vec3 u_to_light;
uniform vec3 u_eye;
uniform float u_ambient;
uniform float u_intensity;
out vec4 frag;
void main() {
  vec3 n = normalize(v_normal);
  if (!gl_FrontFacing) n = -n;
  vec3 v = normalize(u_eye - v_world);
  float diff = max(dot(n, u_to_light), 0.0);
  vec3 amb = u_ambient * mix(vec3(0.55, 0.50, 0.46), vec3(1.0), 0.5 + 0.5 * n.y);
  vec3 h = normalize(u_to_light + v);
  float spec = diff > 0.0 ? v_material.a * pow(max(dot(n, h), 0.0), v_shininess) : 0.0;
  vec3 c = v_material.rgb * (amb + u_intensity * diff + 0.15 * max(dot(n, v), 0.0)) + vec3(spec);
  frag = vec4(sqrt(clamp(c, 0.0, 1.0)), 1.0);
}
)";

const char* kShadowFragment = R"(#version 330 core
uniform float u_darkness;
out vec4 frag;
void main() { frag = vec4(0.0, 0.0, 0.0, u_darkness); }
)";

const char* kFloorVertex = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
uniform mat4 u_view_proj;
uniform float u_half;
uniform float u_y;
out vec3 v_world;
void main() {
  v_world = vec3(a_pos.x * u_half, u_y, a_pos.z * u_half);
  gl_Position = u_view_proj * vec4(v_world, 1.0);
}
)";

// Grid lines a pixel or so wide at any distance (fwidth), every other one darker; the floor
// fades into the background towards its edge so there is no visible horizon line. The colours
// arrive lit and gamma-encoded (computed once per frame on the CPU, not per pixel).
const char* kFloorFragment = R"(#version 330 core
in vec3 v_world;
uniform vec3 u_color;
uniform vec3 u_line;
uniform vec3 u_background;
uniform float u_spacing;
uniform float u_half;
out vec4 frag;
float grid(vec2 p, float width) {
  vec2 g = abs(fract(p - 0.5) - 0.5) / (fwidth(p) * width);
  return 1.0 - min(min(g.x, g.y), 1.0);
}
void main() {
  vec2 p = v_world.xz / u_spacing;
  float minor = grid(p, 1.0);
  float major = grid(p * 0.5, 1.5);
  vec3 c = mix(u_color, u_line, max(0.55 * minor, major));
  float fade = smoothstep(0.35 * u_half, 0.95 * u_half, length(v_world.xz));
  frag = vec4(mix(c, u_background, fade), 1.0);
}
)";

GLuint compile(GLenum type, const char* src) {
  const GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    throw Error("OSMesa", std::string("shader compilation failed: ") + log);
  }
  return s;
}

GLuint link(const char* vs, const char* fs) {
  const GLuint v = compile(GL_VERTEX_SHADER, vs), f = compile(GL_FRAGMENT_SHADER, fs);
  const GLuint p = glCreateProgram();
  glAttachShader(p, v);
  glAttachShader(p, f);
  glLinkProgram(p);
  glDeleteShader(v);
  glDeleteShader(f);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetProgramInfoLog(p, sizeof log, nullptr, log);
    throw Error("OSMesa", std::string("shader link failed: ") + log);
  }
  return p;
}

// The shaders' output encoding (gamma 2), for colours set from the CPU.
Vec3f gamma(const Vec3f& c) { return c.cwiseMax(0.0f).cwiseMin(1.0f).cwiseSqrt(); }

}  // namespace

// Every item of a scene is transformed on the CPU into one vertex buffer and drawn with one
// call (and its shadow with a second one): on llvmpipe each draw call costs ~0.4 ms whatever
// its size (measured: 77 capsule parts took 36 ms of CPU as 77 calls), while transforming
// 25k vertices costs ~0.2 ms.
struct Vertex {
  float pos[3];
  float normal[3];
  float material[4];
  float shininess;
};

struct Renderer::Impl {
  OSMesaContext ctx = nullptr;
  Image frame;
  GLuint lit = 0, shadow = 0, floor = 0;
  GLuint floor_vao = 0, floor_vbo = 0;
  GLuint batch_vao = 0, batch_vbo = 0, batch_ebo = 0;
  std::vector<Vertex> vertices;
  std::vector<uint32_t> indices;
  // Uniform locations.
  GLint lit_model, lit_vp, lit_light, lit_eye, lit_ambient, lit_intensity;
  GLint sh_model, sh_vp, sh_dark;
  GLint fl_vp, fl_half, fl_y, fl_color, fl_line, fl_bg, fl_spacing;

  void make_current() {
    if (OSMesaGetCurrentContext() != ctx) {
      if (!OSMesaMakeCurrent(ctx, frame.bgra.data(), GL_UNSIGNED_BYTE, frame.width, frame.height))
        throw Error("OSMesa", "cannot make the context current");
      OSMesaPixelStore(OSMESA_Y_UP, 0);
    }
  }

  // Shadow casters first, so the shadow pass draws a prefix of the index buffer. Returns the
  // number of shadow-caster indices.
  size_t batch(const Scene& scene) {
    vertices.clear();
    indices.clear();
    size_t caster_indices = 0;
    for (int pass = 0; pass < 2; ++pass) {
      for (const DrawItem& item : scene.items) {
        if (!item.mesh || item.casts_shadow != (pass == 0)) continue;
        const Mesh& m = *item.mesh;
        const Eigen::Matrix3f A = item.transform.topLeftCorner<3, 3>();
        const Eigen::Vector3f t = item.transform.topRightCorner<3, 1>();
        const Eigen::Matrix3f N = A.inverse().transpose();
        const uint32_t base = static_cast<uint32_t>(vertices.size());
        const int nv = m.vertices();
        const bool has_normals = m.normals.size() == m.positions.size();
        vertices.resize(vertices.size() + nv);
        Vertex* out = vertices.data() + base;
        for (int v = 0; v < nv; ++v) {
          const Eigen::Vector3f p = A * Eigen::Map<const Eigen::Vector3f>(&m.positions[3 * v]) + t;
          Eigen::Vector3f n = has_normals ? Eigen::Vector3f(N * Eigen::Map<const Eigen::Vector3f>(&m.normals[3 * v]))
                                          : Eigen::Vector3f::UnitY();
          const float len = n.norm();
          if (len > 0) n /= len;
          Vertex& o = out[v];
          o.pos[0] = p.x(), o.pos[1] = p.y(), o.pos[2] = p.z();
          o.normal[0] = n.x(), o.normal[1] = n.y(), o.normal[2] = n.z();
          o.material[0] = item.material.color.x(), o.material[1] = item.material.color.y();
          o.material[2] = item.material.color.z(), o.material[3] = item.material.specular;
          o.shininess = item.material.shininess;
        }
        for (uint32_t i : m.indices) indices.push_back(base + i);
      }
      if (pass == 0) caster_indices = indices.size();
    }
    glBindVertexArray(batch_vao);
    glBindBuffer(GL_ARRAY_BUFFER, batch_vbo);
    glBufferData(GL_ARRAY_BUFFER, vertices.size() * sizeof(Vertex), vertices.data(), GL_STREAM_DRAW);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, indices.size() * sizeof(uint32_t), indices.data(), GL_STREAM_DRAW);
    return caster_indices;
  }
};

Renderer::Renderer(int width, int height) : impl_(std::make_unique<Impl>()) {
  if (width <= 0 || height <= 0 || width > 8192 || height > 8192)
    throw Error("OSMesa", "image size " + std::to_string(width) + " x " + std::to_string(height) + " out of range");
  Impl& r = *impl_;
  const int attribs[] = {OSMESA_FORMAT, OSMESA_BGRA, OSMESA_DEPTH_BITS, 24, OSMESA_STENCIL_BITS, 8,
                         OSMESA_PROFILE, OSMESA_CORE_PROFILE, OSMESA_CONTEXT_MAJOR_VERSION, 3,
                         OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
  r.ctx = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!r.ctx) throw Error("OSMesa", "cannot create a GL 3.3 core-profile context (libosmesa6)");
  r.frame.width = width;
  r.frame.height = height;
  r.frame.bgra.assign(static_cast<size_t>(width) * height * 4, 0);
  try {
    r.make_current();
    r.lit = link(kLitVertex, kLitFragment);
    r.shadow = link(kLitVertex, kShadowFragment);
    r.floor = link(kFloorVertex, kFloorFragment);
  } catch (...) {
    OSMesaDestroyContext(r.ctx);
    throw;
  }
  auto loc = [](GLuint p, const char* n) { return glGetUniformLocation(p, n); };
  r.lit_model = loc(r.lit, "u_model");
  r.lit_vp = loc(r.lit, "u_view_proj");
  r.lit_light = loc(r.lit, "u_to_light");
  r.lit_eye = loc(r.lit, "u_eye");
  r.lit_ambient = loc(r.lit, "u_ambient");
  r.lit_intensity = loc(r.lit, "u_intensity");
  r.sh_model = loc(r.shadow, "u_model");
  r.sh_vp = loc(r.shadow, "u_view_proj");
  r.sh_dark = loc(r.shadow, "u_darkness");
  r.fl_vp = loc(r.floor, "u_view_proj");
  r.fl_half = loc(r.floor, "u_half");
  r.fl_y = loc(r.floor, "u_y");
  r.fl_color = loc(r.floor, "u_color");
  r.fl_line = loc(r.floor, "u_line");
  r.fl_bg = loc(r.floor, "u_background");
  r.fl_spacing = loc(r.floor, "u_spacing");

  const float quad[] = {-1, 0, -1, 1, 0, -1, 1, 0, 1, -1, 0, -1, 1, 0, 1, -1, 0, 1};
  glGenVertexArrays(1, &r.floor_vao);
  glGenBuffers(1, &r.floor_vbo);
  glBindVertexArray(r.floor_vao);
  glBindBuffer(GL_ARRAY_BUFFER, r.floor_vbo);
  glBufferData(GL_ARRAY_BUFFER, sizeof quad, quad, GL_STATIC_DRAW);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
  glEnableVertexAttribArray(0);

  glGenVertexArrays(1, &r.batch_vao);
  glGenBuffers(1, &r.batch_vbo);
  glGenBuffers(1, &r.batch_ebo);
  glBindVertexArray(r.batch_vao);
  glBindBuffer(GL_ARRAY_BUFFER, r.batch_vbo);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, r.batch_ebo);
  const GLsizei stride = sizeof(Vertex);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(offsetof(Vertex, pos)));
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(offsetof(Vertex, normal)));
  glVertexAttribPointer(2, 4, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(offsetof(Vertex, material)));
  glVertexAttribPointer(3, 1, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(offsetof(Vertex, shininess)));
  for (GLuint a = 0; a < 4; ++a) glEnableVertexAttribArray(a);
  glBindVertexArray(0);
}

Renderer::~Renderer() {
  if (impl_ && impl_->ctx) {
    impl_->make_current();
    glDeleteBuffers(1, &impl_->batch_vbo);
    glDeleteBuffers(1, &impl_->batch_ebo);
    glDeleteVertexArrays(1, &impl_->batch_vao);
    glDeleteProgram(impl_->lit);
    glDeleteProgram(impl_->shadow);
    glDeleteProgram(impl_->floor);
    glDeleteBuffers(1, &impl_->floor_vbo);
    glDeleteVertexArrays(1, &impl_->floor_vao);
    OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
    OSMesaDestroyContext(impl_->ctx);
  }
}

int Renderer::width() const { return impl_->frame.width; }
int Renderer::height() const { return impl_->frame.height; }

std::string Renderer::info() const {
  impl_->make_current();
  const auto* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  const auto* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  return std::string(renderer ? renderer : "?") + "; " + (version ? version : "?");
}

void Renderer::draw(const Scene& scene, const Camera& camera, Viewport vp) {
  Impl& r = *impl_;
  r.make_current();
  if (vp.width <= 0 || vp.height <= 0) vp = {0, 0, r.frame.width, r.frame.height};
  const int gl_y = r.frame.height - (vp.y + vp.height);  // GL's origin is the bottom-left
  glViewport(vp.x, gl_y, vp.width, vp.height);
  glEnable(GL_SCISSOR_TEST);
  glScissor(vp.x, gl_y, vp.width, vp.height);
  const Vec3f bg = gamma(scene.background);
  glClearColor(bg.x(), bg.y(), bg.z(), 1.0f);
  glClearStencil(0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glDepthMask(GL_TRUE);
  glDisable(GL_CULL_FACE);  // body meshes need not be closed: light both sides instead

  const Mat4f view_proj = perspective(camera, float(vp.width) / float(vp.height)) * look_at(camera);
  const Vec3f L = scene.light.to_light.normalized();

  // The figures first: the floor behind them then fails the depth test before its shader runs,
  // and the shadows, drawn last onto the floor only, fail it wherever a figure is in front.
  const size_t caster_indices = r.batch(scene);
  const Mat4f identity = Mat4f::Identity();
  glUseProgram(r.lit);
  glUniformMatrix4fv(r.lit_model, 1, GL_FALSE, identity.data());
  glUniformMatrix4fv(r.lit_vp, 1, GL_FALSE, view_proj.data());
  glUniform3fv(r.lit_light, 1, L.data());
  glUniform3fv(r.lit_eye, 1, camera.eye.data());
  glUniform1f(r.lit_ambient, scene.light.ambient);
  glUniform1f(r.lit_intensity, scene.light.intensity);
  if (!r.indices.empty()) {
    glBindVertexArray(r.batch_vao);
    glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(r.indices.size()), GL_UNSIGNED_INT, nullptr);
  }
  if (scene.floor.visible) {
    glUseProgram(r.floor);
    glUniformMatrix4fv(r.fl_vp, 1, GL_FALSE, view_proj.data());
    glUniform1f(r.fl_half, scene.floor.half_size);
    glUniform1f(r.fl_y, scene.floor.y);
    const float light = scene.light.ambient + scene.light.intensity * std::max(0.0f, L.y());
    const Vec3f floor_color = gamma(scene.floor.color * light), line_color = gamma(scene.floor.line_color * light);
    glUniform3fv(r.fl_color, 1, floor_color.data());
    glUniform3fv(r.fl_line, 1, line_color.data());
    glUniform3fv(r.fl_bg, 1, bg.data());
    glUniform1f(r.fl_spacing, scene.floor.spacing);
    glBindVertexArray(r.floor_vao);
    glDrawArrays(GL_TRIANGLES, 0, 6);
  }

  if (scene.floor.visible && scene.shadows && L.y() > 0.05f && caster_indices > 0) {
    // p' = p - L (p.y - h) / L.y: every point slides along the light onto the plane y = h.
    const float h = scene.floor.y + 0.002f;
    Mat4f S = Mat4f::Identity();
    S(0, 1) = -L.x() / L.y();
    S(0, 3) = L.x() / L.y() * h;
    S(1, 1) = 0;
    S(1, 3) = h;
    S(2, 1) = -L.z() / L.y();
    S(2, 3) = L.z() / L.y() * h;
    glUseProgram(r.shadow);
    glUniformMatrix4fv(r.sh_vp, 1, GL_FALSE, view_proj.data());
    glUniform1f(r.sh_dark, scene.shadow_darkness);
    glUniformMatrix4fv(r.sh_model, 1, GL_FALSE, S.data());
    glEnable(GL_BLEND);
    glBlendFunc(GL_ZERO, GL_ONE_MINUS_SRC_ALPHA);
    glEnable(GL_STENCIL_TEST);
    glStencilFunc(GL_EQUAL, 0, 0xFF);
    glStencilOp(GL_KEEP, GL_KEEP, GL_INCR);
    glDepthMask(GL_FALSE);
    glBindVertexArray(r.batch_vao);
    glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(caster_indices), GL_UNSIGNED_INT, nullptr);
    glDepthMask(GL_TRUE);
    glDisable(GL_STENCIL_TEST);
    glDisable(GL_BLEND);
  }

  glBindVertexArray(0);
  glDisable(GL_SCISSOR_TEST);
}

const Image& Renderer::finish() {
  impl_->make_current();
  glFinish();
  return impl_->frame;
}

void write_image(const std::filesystem::path& path, const Image& image) {
  if (image.width <= 0 || image.height <= 0) throw Error(path.string(), "empty image");
  const cv::Mat bgra(image.height, image.width, CV_8UC4, const_cast<uint8_t*>(image.bgra.data()));
  cv::Mat bgr;
  cv::cvtColor(bgra, bgr, cv::COLOR_BGRA2BGR);
  std::string ext = path.extension().string();
  if (ext.empty()) ext = ".png";
  std::vector<uint8_t> bytes;
  try {
    if (!cv::imencode(ext, bgr, bytes)) throw Error(path.string(), "cannot encode the image as " + ext);
  } catch (const cv::Exception& e) {
    throw Error(path.string(), "cannot encode the image as " + ext + ": " + e.what());
  }
  write_file_atomic(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

void draw_text(Image* image, const std::string& text, int x, int y, double scale) {
  cv::Mat m(image->height, image->width, CV_8UC4, image->bgra.data());
  const int thick = std::max(1, static_cast<int>(std::lround(2 * scale)));
  cv::putText(m, text, cv::Point(x, y), cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(250, 250, 250, 255),
              thick + 3, cv::LINE_AA);
  cv::putText(m, text, cv::Point(x, y), cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(40, 35, 30, 255), thick,
              cv::LINE_AA);
}

int text_width(const std::string& text, double scale) {
  int base = 0;
  const int thick = std::max(1, static_cast<int>(std::lround(2 * scale)));
  return cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, thick + 3, &base).width;
}

}  // namespace sh::render
