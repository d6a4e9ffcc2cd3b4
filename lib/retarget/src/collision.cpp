#include "sh/retarget/collision.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <embree3/rtcore.h>

#include "sh/motion/rotation.h"

namespace sh::retarget {
namespace {

struct Mesh {
  std::vector<Eigen::Vector3f> v;
  std::vector<Eigen::Vector3i> f;
  std::vector<Eigen::Vector3f> samples;  // ray origins (local)
};

void add_tri(Mesh* m, int a, int b, int c) { m->f.emplace_back(a, b, c); }

// A closed surface of revolution about z: rings of (radius, z) from the bottom pole to the top.
void lathe(const std::vector<std::pair<double, double>>& profile, int seg, Mesh* m) {
  const int base = static_cast<int>(m->v.size());
  const int bottom = base;
  m->v.emplace_back(0.f, 0.f, static_cast<float>(profile.front().second));
  const int rings = static_cast<int>(profile.size()) - 2;
  for (int r = 1; r <= rings; ++r) {
    for (int s = 0; s < seg; ++s) {
      const double a = 2 * M_PI * s / seg;
      m->v.emplace_back(static_cast<float>(profile[r].first * std::cos(a)),
                        static_cast<float>(profile[r].first * std::sin(a)),
                        static_cast<float>(profile[r].second));
    }
  }
  const int top = static_cast<int>(m->v.size());
  m->v.emplace_back(0.f, 0.f, static_cast<float>(profile.back().second));
  auto ring = [&](int r, int s) { return base + 1 + (r - 1) * seg + (s % seg); };
  for (int s = 0; s < seg; ++s) add_tri(m, bottom, ring(1, s + 1), ring(1, s));
  for (int r = 1; r < rings; ++r) {
    for (int s = 0; s < seg; ++s) {
      add_tri(m, ring(r, s), ring(r, s + 1), ring(r + 1, s + 1));
      add_tri(m, ring(r, s), ring(r + 1, s + 1), ring(r + 1, s));
    }
  }
  for (int s = 0; s < seg; ++s) add_tri(m, top, ring(rings, s), ring(rings, s + 1));
}

Mesh tessellate(const robot::Geom& g, int seg) {
  Mesh m;
  const double r = g.size[0], h = g.size[1];
  std::vector<std::pair<double, double>> prof;
  const int cap = std::max(2, seg / 4);
  switch (g.type) {
    case robot::GeomType::kSphere:
    case robot::GeomType::kCapsule: {
      const double hh = g.type == robot::GeomType::kCapsule ? h : 0.0;
      for (int i = 0; i <= cap; ++i) {
        const double a = -M_PI / 2 + (M_PI / 2) * i / cap;
        prof.emplace_back(r * std::cos(a), -hh + r * std::sin(a));
      }
      for (int i = (hh > 0 ? 0 : 1); i <= cap; ++i) {
        const double a = (M_PI / 2) * i / cap;
        prof.emplace_back(r * std::cos(a), hh + r * std::sin(a));
      }
      lathe(prof, seg, &m);
      break;
    }
    case robot::GeomType::kCylinder:
      prof = {{0, -h}, {r, -h}, {r, -h / 3}, {r, h / 3}, {r, h}, {0, h}};
      lathe(prof, seg, &m);
      break;
    case robot::GeomType::kBox: {
      const int n = 3;  // grid per face: samples away from the corners too
      for (int axis = 0; axis < 3; ++axis) {
        for (int sign = -1; sign <= 1; sign += 2) {
          const int u = (axis + 1) % 3, w = (axis + 2) % 3;
          const int base = static_cast<int>(m.v.size());
          for (int i = 0; i <= n; ++i) {
            for (int j = 0; j <= n; ++j) {
              Eigen::Vector3f p;
              p[axis] = static_cast<float>(sign * g.size[axis]);
              p[u] = static_cast<float>(g.size[u] * (2.0 * i / n - 1));
              p[w] = static_cast<float>(g.size[w] * (2.0 * j / n - 1));
              m.v.push_back(p);
            }
          }
          for (int i = 0; i < n; ++i) {
            for (int j = 0; j < n; ++j) {
              const int a = base + i * (n + 1) + j, b = a + 1, c = a + n + 1, d = c + 1;
              if (sign > 0) { add_tri(&m, a, c, d); add_tri(&m, a, d, b); }
              else { add_tri(&m, a, d, c); add_tri(&m, a, b, d); }
            }
          }
        }
      }
      break;
    }
  }
  // Place in the body frame.
  const Eigen::Matrix3f R = motion::quat_to_matrix(g.quat).cast<float>();
  const Eigen::Vector3f t = g.pos.cast<float>();
  for (Eigen::Vector3f& p : m.v) p = R * p + t;
  m.samples = m.v;
  return m;
}

// Hits are counted per (instance, geometry) and always rejected, so the ray runs through
// the whole scene.
struct HitCounter {
  RTCIntersectContext ctx;  // first member: Embree hands back its address
  std::vector<unsigned char>* parity;
  std::vector<int>* touched;
  int stride;
};

void count_hit(const RTCFilterFunctionNArguments* args) {
  auto* c = reinterpret_cast<HitCounter*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    const unsigned inst = RTCHitN_instID(args->hit, args->N, i, 0);
    const unsigned geom = RTCHitN_geomID(args->hit, args->N, i);
    const int key = static_cast<int>(inst) * c->stride + static_cast<int>(geom);
    if ((*c->parity)[key] == 0 && std::find(c->touched->begin(), c->touched->end(), key) == c->touched->end()) {
      c->touched->push_back(key);
    }
    (*c->parity)[key] ^= 1;
    args->valid[i] = 0;
  }
}

}  // namespace

struct SelfCollision::Impl {
  const robot::RobotModel& model;
  RTCDevice device = nullptr;
  RTCScene top = nullptr;
  std::vector<RTCScene> body_scenes;
  std::vector<int> inst_body;   // instance id -> body
  std::vector<int> body_inst;   // body -> instance id or -1
  std::vector<Mesh> meshes;     // per body (all geoms merged, for samples and bounds)
  std::vector<Eigen::AlignedBox3f> local_box;
  std::vector<std::vector<char>> skip;  // body x body
  std::vector<std::pair<int, int>> excluded;
  std::vector<unsigned char> parity;
  std::vector<int> touched;
  int stride = 1;
  int triangles = 0;

  explicit Impl(const robot::RobotModel& m) : model(m) {}
  ~Impl() {
    if (top) rtcReleaseScene(top);
    for (RTCScene s : body_scenes) if (s) rtcReleaseScene(s);
    if (device) rtcReleaseDevice(device);
  }

  std::vector<std::pair<int, int>> run(const robot::RobotData& data, bool honour_skip) {
    const int nb = model.nbody();
    // Place the instances.
    std::vector<Eigen::AlignedBox3f> world(nb);
    for (size_t k = 0; k < inst_body.size(); ++k) {
      const int b = inst_body[k];
      float xfm[12];
      for (int c = 0; c < 3; ++c) {
        for (int r = 0; r < 3; ++r) xfm[3 * c + r] = static_cast<float>(data.xmat[b](r, c));
      }
      for (int r = 0; r < 3; ++r) xfm[9 + r] = static_cast<float>(data.xpos[b][r]);
      RTCGeometry g = rtcGetGeometry(top, static_cast<unsigned>(k));
      rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
      rtcCommitGeometry(g);
      const Eigen::Matrix3f R = data.xmat[b].cast<float>();
      const Eigen::Vector3f t = data.xpos[b].cast<float>();
      Eigen::AlignedBox3f box;
      for (int c = 0; c < 8; ++c) box.extend(R * local_box[b].corner(static_cast<Eigen::AlignedBox3f::CornerType>(c)) + t);
      world[b] = box;
    }
    rtcCommitScene(top);

    static const float kDirs[3][3] = {{0.5773503f, 0.5773503f, 0.5773503f},
                                      {-0.2672612f, 0.5345225f, -0.8017837f},
                                      {0.8164966f, -0.4082483f, -0.4082483f}};
    std::vector<std::pair<int, int>> hits;
    std::vector<int> candidates;
    std::vector<char> found(nb, 0);
    for (size_t ka = 0; ka < inst_body.size(); ++ka) {
      const int a = inst_body[ka];
      candidates.clear();
      for (size_t kb = 0; kb < inst_body.size(); ++kb) {
        const int b = inst_body[kb];
        if (b == a || (honour_skip && skip[a][b])) continue;
        if (world[a].intersects(world[b])) candidates.push_back(b);
      }
      if (candidates.empty()) continue;
      std::fill(found.begin(), found.end(), 0);
      const Eigen::Matrix3f R = data.xmat[a].cast<float>();
      const Eigen::Vector3f t = data.xpos[a].cast<float>();
      for (const Eigen::Vector3f& s : meshes[a].samples) {
        const Eigen::Vector3f p = R * s + t;
        // Only points inside some candidate's box can be inside it.
        bool any = false;
        for (int b : candidates) any = any || (!found[b] && world[b].contains(p));
        if (!any) continue;
        std::vector<int> votes(nb, 0);
        for (const auto& d : kDirs) {
          HitCounter hc;
          rtcInitIntersectContext(&hc.ctx);
          hc.ctx.filter = count_hit;
          hc.parity = &parity;
          hc.touched = &touched;
          hc.stride = stride;
          RTCRayHit rh;
          rh.ray.org_x = p.x(); rh.ray.org_y = p.y(); rh.ray.org_z = p.z();
          rh.ray.dir_x = d[0]; rh.ray.dir_y = d[1]; rh.ray.dir_z = d[2];
          rh.ray.tnear = 0.f;
          rh.ray.tfar = std::numeric_limits<float>::infinity();
          rh.ray.mask = 0xFFFFFFFFu;
          rh.ray.flags = 0;
          rh.ray.time = 0.f;
          rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
          rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
          rtcIntersect1(top, &hc.ctx, &rh);
          // Body b gets a vote when any of its geoms was crossed an odd number of times.
          std::vector<char> odd(nb, 0);
          for (int key : touched) {
            if (parity[key]) odd[inst_body[key / stride]] = 1;
            parity[key] = 0;
          }
          touched.clear();
          for (int b : candidates) votes[b] += odd[b];
        }
        for (int b : candidates) {
          if (votes[b] >= 2) found[b] = 1;
        }
      }
      for (int b : candidates) {
        if (!found[b]) continue;
        const std::pair<int, int> pr(std::min(a, b), std::max(a, b));
        if (std::find(hits.begin(), hits.end(), pr) == hits.end()) hits.push_back(pr);
      }
    }
    std::sort(hits.begin(), hits.end());
    return hits;
  }
};

SelfCollision::SelfCollision(const robot::RobotModel& model, int exclude_within, int segments)
    : impl_(new Impl(model)) {
  Impl& m = *impl_;
  m.device = rtcNewDevice("threads=1");
  if (!m.device) throw std::runtime_error("Embree: cannot create a device");
  m.top = rtcNewScene(m.device);
  rtcSetSceneFlags(m.top, RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION | RTC_SCENE_FLAG_DYNAMIC);
  rtcSetSceneBuildQuality(m.top, RTC_BUILD_QUALITY_LOW);
  const int nb = model.nbody();
  m.meshes.resize(nb);
  m.local_box.resize(nb);
  m.body_inst.assign(nb, -1);
  int max_geoms = 1;
  for (int b = 0; b < nb; ++b) max_geoms = std::max<int>(max_geoms, static_cast<int>(model.bodies[b].geoms.size()));
  m.stride = max_geoms;
  for (int b = 0; b < nb; ++b) {
    const auto& geoms = model.bodies[b].geoms;
    if (geoms.empty()) continue;
    RTCScene s = rtcNewScene(m.device);
    // MEDIUM quality, no spatial splits: a triangle sits in one leaf, so the filter sees each
    // crossing once.
    rtcSetSceneBuildQuality(s, RTC_BUILD_QUALITY_MEDIUM);
    // The filter runs in the scene that holds the triangles, so it needs the flag too.
    rtcSetSceneFlags(s, RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
    for (const robot::Geom& g : geoms) {
      const Mesh mesh = tessellate(g, segments);
      RTCGeometry geom = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_TRIANGLE);
      auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                             3 * sizeof(float), mesh.v.size()));
      auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                3 * sizeof(unsigned), mesh.f.size()));
      for (size_t i = 0; i < mesh.v.size(); ++i) {
        for (int c = 0; c < 3; ++c) vb[3 * i + c] = mesh.v[i][c];
        m.local_box[b].extend(mesh.v[i]);
      }
      for (size_t i = 0; i < mesh.f.size(); ++i) {
        for (int c = 0; c < 3; ++c) ib[3 * i + c] = static_cast<unsigned>(mesh.f[i][c]);
      }
      rtcCommitGeometry(geom);
      rtcAttachGeometry(s, geom);
      rtcReleaseGeometry(geom);
      m.triangles += static_cast<int>(mesh.f.size());
      m.meshes[b].samples.insert(m.meshes[b].samples.end(), mesh.samples.begin(), mesh.samples.end());
    }
    rtcCommitScene(s);
    m.body_scenes.push_back(s);
    RTCGeometry inst = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(inst, s);
    const float ident[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
    rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, ident);
    rtcCommitGeometry(inst);
    const unsigned id = rtcAttachGeometry(m.top, inst);
    rtcReleaseGeometry(inst);
    if (static_cast<int>(id) != static_cast<int>(m.inst_body.size())) throw std::runtime_error("Embree: unexpected instance id");
    m.body_inst[b] = static_cast<int>(id);
    m.inst_body.push_back(b);
  }
  m.parity.assign(m.inst_body.size() * m.stride + 1, 0);
  m.skip.assign(nb, std::vector<char>(nb, 0));
  auto exclude = [&](int a, int b) {
    if (a == b || m.skip[a][b]) return;
    m.skip[a][b] = m.skip[b][a] = 1;
    m.excluded.emplace_back(std::min(a, b), std::max(a, b));
  };
  // Bodies at most `exclude_within` joints apart in the tree (a body and its parent at 1; the
  // pelvis and the torso, with the two waist links between them, at 3): their coarse hulls
  // meet inside the joints' ranges where the real shells are shaped to clear each other.
  auto depth = [&](int b) { int d = 0; for (int p = model.bodies[b].parent; p >= 0; p = model.bodies[p].parent) ++d; return d; };
  for (int a = 0; a < nb; ++a) {
    if (m.body_inst[a] < 0) continue;
    for (int b = a + 1; b < nb; ++b) {
      if (m.body_inst[b] < 0) continue;
      int x = a, y = b, dx = depth(a), dy = depth(b), dist = 0;
      while (dx > dy) { x = model.bodies[x].parent; --dx; ++dist; }
      while (dy > dx) { y = model.bodies[y].parent; --dy; ++dist; }
      while (x != y) { x = model.bodies[x].parent; y = model.bodies[y].parent; dist += 2; }
      if (dist <= exclude_within) exclude(a, b);
    }
  }
  // Pairs already inside each other at the zero pose.
  robot::RobotData data = robot::make_data(model);
  robot::forward_kinematics(model, model.base_pos0, model.base_quat0, Eigen::VectorXd::Zero(model.nq()), &data);
  for (const auto& pr : m.run(data, true)) exclude(pr.first, pr.second);
  std::sort(m.excluded.begin(), m.excluded.end());
}

SelfCollision::~SelfCollision() = default;

std::vector<std::pair<int, int>> SelfCollision::check(const robot::RobotData& data) { return impl_->run(data, true); }
const std::vector<std::pair<int, int>>& SelfCollision::excluded() const { return impl_->excluded; }
int SelfCollision::num_triangles() const { return impl_->triangles; }
int SelfCollision::num_bodies() const { return static_cast<int>(impl_->inst_body.size()); }

}  // namespace sh::retarget
