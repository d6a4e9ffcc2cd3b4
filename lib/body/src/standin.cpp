// The built-in stand-in body: the CC0 MakeHuman skeleton (standin_skeleton.cpp) dressed in a
// procedural mesh, so that skinning, rendering and mesh export work without the licensed
// SMPL-X file. Nothing here comes from a licensed model, and no MakeHuman mesh is copied: the
// surface is made of tubes along the bones and ellipsoids at the joints, sized by hand.
//
// How each SMPL-X ingredient is made:
//  * v_template, faces: per bone a tube (elliptic rings) from the parent joint to the joint,
//    "tip" tubes past the leaf joints (toes, fingertips, chin), a heel, ellipsoids at the
//    larger joints and an ellipsoid skull reaching the top of MakeHuman's head bone.
//  * weights: a tube between joints p and j moves with p (as in SMPL-X, the segment after a
//    joint follows that joint's rotation); within one joint-radius of either end it blends
//    linearly to 50/50 with the neighbouring joint, and a joint's ellipsoid blends across its
//    centre, so elbows and knees bend smoothly instead of tearing.
//  * J_regressor: each joint averages one ring of vertices centred on it (an ellipse of
//    equally spaced angles, whose mean is its centre), so J_regressor * v_template gives the
//    rest joints to rounding.
//  * shapedirs: beta 0 scales the body about the floor point below the pelvis by 0.1 m of
//    height per unit (GMR's 1.66 + 0.1 * beta0 heuristic); beta 1 pushes every vertex away
//    from its bone axis by 10 % per unit (girth). The regressor rings are symmetric about
//    their centre, so beta 1 leaves the joints where they are.
//  * no expression directions, no pose blend shapes (posedirs has 0 columns), no mean hand.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "sh/body/model.h"
#include "standin_skeleton.h"

namespace sh::body {

namespace standin {
Point tip(std::string_view name) {
  for (const NamedPoint& t : kTips) {
    if (name == t.name) return t.p;
  }
  throw std::out_of_range("stand-in: no tip named '" + std::string(name) + "'");
}
}  // namespace standin

namespace {

using Vec3 = Eigen::Vector3d;
constexpr int kJ = motion::kNumJoints;
constexpr double kPi = 3.14159265358979323846;
constexpr double kHeightPerBeta = 0.1;  // metres of height per unit of beta 0
constexpr double kGirthPerBeta = 0.1;   // relative girth per unit of beta 1
constexpr double kSoleRadius = 0.028;   // half-thickness of the foot under the ball joint
constexpr double kSoleDepth = 1.30;     // soles below the model origin (see make_standin)

Vec3 vec(const standin::Point& p) { return Vec3(p[0], p[1], p[2]); }
Vec3 joint(int j) { return vec(standin::kRestJoints[static_cast<std::size_t>(j)]); }
Vec3 tip_point(const char* name) { return vec(standin::tip(name)); }

bool is_finger(int j) { return j >= 25; }
bool is_face(int j) { return j >= 22 && j <= 24; }  // jaw, eyes: rigid features on the head

// Cross-section half-axes (metres): `a` along the frame's u, `b` along w (see Frame).
struct Radii {
  double a, b;
};
// The extent of a joint along its bone: ellipsoid half-axis and blend length of the tubes.
double extent(Radii r) { return std::min(r.a, r.b); }

Radii joint_radii(int j) {
  if (is_finger(j)) {
    const int k = (j - 25) % 3;  // 0, 1, 2 = finger joint 1, 2, 3
    const bool thumb = ((j - 25) / 3) % 5 == 4;
    const double r = thumb ? 0.013 - 0.0015 * k : 0.011 - 0.0012 * k;
    return {r, r};
  }
  // Body joints 0..24, by hand: roughly a slim adult, left and right alike.
  static const Radii kBody[25] = {
      {0.140, 0.100},                              // 0 pelvis: wide, shallow
      {0.085, 0.085},       {0.085, 0.085},        // 1, 2 hips
      {0.130, 0.092},                              // 3 spine1 (waist)
      {0.055, 0.055},       {0.055, 0.055},        // 4, 5 knees
      {0.140, 0.095},                              // 6 spine2
      {0.040, 0.040},       {0.040, 0.040},        // 7, 8 ankles
      {0.155, 0.100},                              // 9 spine3 (chest)
      {kSoleRadius, 0.040}, {kSoleRadius, 0.040},  // 10, 11 ball of the foot: flat, wide
      {0.055, 0.055},                              // 12 neck
      {0.050, 0.050},       {0.050, 0.050},        // 13, 14 collars
      {0.050, 0.050},                              // 15 head joint (top of the neck)
      {0.050, 0.050},       {0.050, 0.050},        // 16, 17 shoulders
      {0.040, 0.040},       {0.040, 0.040},        // 18, 19 elbows
      {0.020, 0.035},       {0.020, 0.035},        // 20, 21 wrists: thin, wide
      {0.030, 0.030},                              // 22 jaw
      {0.012, 0.012},       {0.012, 0.012}};       // 23, 24 eyes
  return kBody[j];
}

// The child whose tube continues this joint's cross-section (others start with their own).
int main_child(int p) {
  switch (p) {
    case 0: return 3;    // pelvis -> spine1
    case 9: return 12;   // spine3 -> neck
    case 15: return -1;  // head: skull, jaw and eyes are separate shapes
    case 20:
    case 21: return -1;  // wrist: the palm is made of the finger tubes
    default: break;
  }
  for (int j = 0; j < kJ; ++j) {
    if (motion::kParents[j] == p) return j;
  }
  return -1;
}

// An orthonormal frame (d = axis, u, w = d x u). Near-vertical axes take u from +x, so `a`
// is the half-width and `b` the half-depth; other axes take u from +y (`a` = half-thickness).
struct Frame {
  Vec3 d, u, w;
};

Frame frame_for(const Vec3& axis) {
  Frame f;
  f.d = axis.normalized();
  const Vec3 ref = std::abs(f.d.y()) > 0.7 ? Vec3::UnitX() : Vec3::UnitY();
  f.u = (ref - ref.dot(f.d) * f.d).normalized();
  f.w = f.d.cross(f.u);
  return f;
}

using Weights = std::map<int, double>;

class MeshBuilder {
 public:
  struct Vertex {
    Vec3 p;
    Vec3 radial;  // offset from the bone axis: the girth direction
    Weights w;
  };

  std::vector<Vertex> verts;
  std::vector<Eigen::Vector3i> faces;
  std::array<std::vector<int>, kJ> regressor_ring;

  // An elliptic ring of n vertices around `centre`.
  std::vector<int> ring(const Vec3& centre, const Frame& f, Radii r, int n, const Weights& w) {
    std::vector<int> ids(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      const double t = 2.0 * kPi * i / n;
      const Vec3 radial = r.a * std::cos(t) * f.u + r.b * std::sin(t) * f.w;
      ids[static_cast<std::size_t>(i)] = add(centre + radial, radial, w);
    }
    return ids;
  }

  // Quads between two rings of equal size, lower -> upper along the axis (outward normals).
  void connect(const std::vector<int>& lo, const std::vector<int>& hi) {
    const int n = static_cast<int>(lo.size());
    for (int i = 0; i < n; ++i) {
      const int i1 = (i + 1) % n;
      faces.emplace_back(lo[i], lo[i1], hi[i1]);
      faces.emplace_back(lo[i], hi[i1], hi[i]);
    }
  }
  void cap(const std::vector<int>& r, int pole, bool bottom) {
    const int n = static_cast<int>(r.size());
    for (int i = 0; i < n; ++i) {
      const int i1 = (i + 1) % n;
      if (bottom) {
        faces.emplace_back(pole, r[i1], r[i]);
      } else {
        faces.emplace_back(r[i], r[i1], pole);
      }
    }
  }

  // A tube from a to b (open ends) with radii interpolated from r0 to r1, moving with
  // `driver`; near the start it blends towards `start_joint`, near the end towards
  // `end_joint` (-1: no blend), each over the given length. Returns the last ring.
  std::vector<int> tube(const Vec3& a, const Vec3& b, Radii r0, Radii r1, int n_around,
                        double spacing, int driver, int start_joint, double start_len,
                        int end_joint, double end_len) {
    const Frame f = frame_for(b - a);
    const double L = (b - a).norm();
    const int segments = std::max(1, static_cast<int>(std::ceil(L / spacing)));
    std::vector<int> prev;
    for (int k = 0; k <= segments; ++k) {
      const double s = L * k / segments;
      const double t = static_cast<double>(k) / segments;
      const Radii r{r0.a + t * (r1.a - r0.a), r0.b + t * (r1.b - r0.b)};
      Weights w;
      const double w0 = start_joint >= 0 ? std::max(0.0, 0.5 - 0.5 * s / start_len) : 0.0;
      const double w1 = end_joint >= 0 ? std::max(0.0, 0.5 - 0.5 * (L - s) / end_len) : 0.0;
      if (w0 > 0) w[start_joint] += w0;
      if (w1 > 0) w[end_joint] += w1;
      w[driver] += 1.0 - w0 - w1;
      std::vector<int> cur = ring(a + s * f.d, f, r, n_around, w);
      if (!prev.empty()) connect(prev, cur);
      prev = std::move(cur);
    }
    return prev;
  }

  // An ellipsoid centred at c with half-axes r.a (u), r_axis (d), r.b (w): `lat` latitude
  // rings (odd, so the middle one is the equator) and two poles. Weights blend from
  // `parent_joint` (at the -d pole) to `joint` (at the +d pole) unless parent_joint is -1.
  // Returns the equator ring.
  std::vector<int> ellipsoid(const Vec3& c, const Frame& f, Radii r, double r_axis, int lat,
                             int n_around, int joint, int parent_joint) {
    auto weights_at = [&](double s) {  // s in [-1, 1] along d
      Weights w;
      if (parent_joint < 0) {
        w[joint] = 1.0;
      } else {
        w[joint] += 0.5 + 0.5 * s;
        w[parent_joint] += 0.5 - 0.5 * s;
      }
      return w;
    };
    const int bottom = add(c - r_axis * f.d, Vec3::Zero(), weights_at(-1.0));
    std::vector<int> prev, equator;
    for (int k = 0; k < lat; ++k) {
      const double phi = -0.5 * kPi + kPi * (k + 1) / (lat + 1);
      const double s = std::sin(phi);
      std::vector<int> cur =
          ring(c + r_axis * s * f.d, f, Radii{r.a * std::cos(phi), r.b * std::cos(phi)}, n_around,
               weights_at(s));
      if (k == lat / 2) equator = cur;
      if (prev.empty()) {
        cap(cur, bottom, true);
      } else {
        connect(prev, cur);
      }
      prev = std::move(cur);
    }
    const int top = add(c + r_axis * f.d, Vec3::Zero(), weights_at(1.0));
    cap(prev, top, false);
    return equator;
  }

 private:
  int add(const Vec3& p, const Vec3& radial, const Weights& w) {
    verts.push_back({p, radial, w});
    return static_cast<int>(verts.size()) - 1;
  }
};

// Resolution: tubes get a ring every `spacing` metres.
constexpr int kAroundBody = 12;
constexpr int kAroundHand = 8;
constexpr double kSpacingBody = 0.035;
constexpr double kSpacingHand = 0.015;

void build_mesh(MeshBuilder* mb) {
  const auto& parents = motion::kParents;

  // Bone tubes parent -> joint. The regressor ring of a finger joint is the end ring of its
  // tube; the other joints use their ellipsoid's equator (below).
  for (int j = 1; j < kJ; ++j) {
    if (is_face(j)) continue;
    const int p = parents[j];
    const bool hand = is_finger(j);
    const Radii r1 = joint_radii(j);
    Radii r0 = main_child(p) == j ? joint_radii(p) : r1;
    if (hand && !is_finger(p)) r0 = Radii{0.012, 0.018};  // palm: thicker and wider at the wrist
    const int start_blend = parents[p] >= 0 ? parents[p] : -1;
    const std::vector<int> end =
        mb->tube(joint(p), joint(j), r0, r1, hand ? kAroundHand : kAroundBody,
                 hand ? kSpacingHand : kSpacingBody, p, start_blend, extent(joint_radii(p)), j,
                 extent(joint_radii(j)));
    if (hand) mb->regressor_ring[static_cast<std::size_t>(j)] = end;
  }

  // Ellipsoids at the joints (not the finger joints); their equators are the regressor rings.
  for (int j = 0; j < kJ; ++j) {
    if (is_finger(j)) continue;
    const int p = parents[j];
    const Vec3 axis = p < 0 ? joint(3) - joint(0) : joint(j) - joint(p);
    const Radii r = joint_radii(j);
    const int blend = (p < 0 || is_face(j)) ? -1 : p;
    mb->regressor_ring[static_cast<std::size_t>(j)] =
        mb->ellipsoid(joint(j), frame_for(axis), r, extent(r), 5, kAroundBody, j, blend);
  }

  // Past the leaf joints: fingertips, toes, chin, each closed by a small ellipsoid.
  auto leaf = [&](int j, const Vec3& tip, Radii r_tip, bool hand, bool blend) {
    const int p = parents[j];
    const int n = hand ? kAroundHand : kAroundBody;
    mb->tube(joint(j), tip, joint_radii(j), r_tip, n, hand ? kSpacingHand : kSpacingBody, j,
             blend ? p : -1, extent(joint_radii(j)), -1, 1.0);
    mb->ellipsoid(tip, frame_for(tip - joint(j)), r_tip, extent(r_tip), 3, n, j, -1);
  };
  static const char* kFingerTips[2][5] = {
      {"left_index_tip", "left_middle_tip", "left_pinky_tip", "left_ring_tip", "left_thumb_tip"},
      {"right_index_tip", "right_middle_tip", "right_pinky_tip", "right_ring_tip",
       "right_thumb_tip"}};
  for (int side = 0; side < 2; ++side) {
    for (int finger = 0; finger < 5; ++finger) {
      const int j3 = 25 + 15 * side + 3 * finger + 2;
      const double r = joint_radii(j3).a * 0.85;
      leaf(j3, tip_point(kFingerTips[side][finger]), Radii{r, r}, true, true);
    }
  }
  leaf(10, tip_point("left_toe"), Radii{0.022, 0.035}, false, true);
  leaf(11, tip_point("right_toe"), Radii{0.022, 0.035}, false, true);
  leaf(22, tip_point("chin"), Radii{0.025, 0.025}, false, false);

  // Heels: behind the ankle, their bottom level with the sole under the ball of the foot.
  for (int ankle : {7, 8}) {
    const int foot = ankle + 3;
    const Vec3 heel(joint(ankle).x(), joint(foot).y(), joint(ankle).z() - 0.045);
    const Radii r{kSoleRadius, kSoleRadius};
    mb->tube(joint(ankle), heel, joint_radii(ankle), r, kAroundBody, kSpacingBody, ankle,
             parents[ankle], extent(joint_radii(ankle)), -1, 1.0);
    mb->ellipsoid(heel, frame_for(heel - joint(ankle)), r, r.a, 3, kAroundBody, ankle, -1);
  }

  // The skull: an ellipsoid whose top is MakeHuman's head-bone tail (the top of the head).
  {
    const Vec3 top = tip_point("head_top");
    const double rx = 0.075, ry = 0.11, rz = 0.095;
    const Vec3 c(0.0, top.y() - ry, joint(15).z() + 0.02);
    Frame f{Vec3::UnitY(), Vec3::UnitX(), Vec3::UnitY().cross(Vec3::UnitX())};
    mb->ellipsoid(c, f, Radii{rx, rz}, ry, 9, 16, 15, -1);
  }
}

BodyModel make_standin() {
  MeshBuilder mb;
  build_mesh(&mb);
  const int V = static_cast<int>(mb.verts.size());

  BodyModel m;
  m.name = "standin";
  m.gender = "neutral";
  m.v_template.resize(V, 3);
  for (int v = 0; v < V; ++v) {
    for (int c = 0; c < 3; ++c) m.v_template(v, c) = mb.verts[static_cast<std::size_t>(v)].p(c);
  }
  m.faces.resize(static_cast<Eigen::Index>(mb.faces.size()), 3);
  for (std::size_t f = 0; f < mb.faces.size(); ++f)
    m.faces.row(static_cast<Eigen::Index>(f)) = mb.faces[f].transpose();

  std::vector<Eigen::Triplet<double>> tw;
  for (int v = 0; v < V; ++v) {
    double sum = 0;
    for (const auto& [j, w] : mb.verts[static_cast<std::size_t>(v)].w) sum += w;
    for (const auto& [j, w] : mb.verts[static_cast<std::size_t>(v)].w) {
      if (w > 0) tw.emplace_back(v, j, w / sum);
    }
  }
  m.weights.resize(V, kJ);
  m.weights.setFromTriplets(tw.begin(), tw.end());

  std::vector<Eigen::Triplet<double>> tr;
  for (int j = 0; j < kJ; ++j) {
    const auto& ring = mb.regressor_ring[static_cast<std::size_t>(j)];
    for (int v : ring) tr.emplace_back(j, v, 1.0 / static_cast<double>(ring.size()));
  }
  m.j_regressor.resize(kJ, V);
  m.j_regressor.setFromTriplets(tr.begin(), tr.end());

  m.rest_joints.resize(kJ, 3);
  for (int j = 0; j < kJ; ++j) {
    for (int c = 0; c < 3; ++c)
      m.rest_joints(j, c) =
          standin::kRestJoints[static_cast<std::size_t>(j)][static_cast<std::size_t>(c)];
  }

  // Height is measured from the lowest vertex (the soles) to the highest (the skull top).
  const double floor = m.v_template.col(1).minCoeff();
  const double height = m.v_template.col(1).maxCoeff() - floor;
  const Vec3 anchor(m.rest_joints(0, 0), floor, m.rest_joints(0, 2));
  m.shapedirs.resize(3 * V, 2);
  for (int v = 0; v < V; ++v) {
    const auto& vx = mb.verts[static_cast<std::size_t>(v)];
    const Vec3 scale = (kHeightPerBeta / height) * (vx.p - anchor);
    const Vec3 girth = kGirthPerBeta * vx.radial;
    for (int c = 0; c < 3; ++c) {
      m.shapedirs(3 * v + c, 0) = scale(c);
      m.shapedirs(3 * v + c, 1) = girth(c);
    }
  }
  m.exprdirs.resize(3 * V, 0);
  m.posedirs.resize(3 * V, 0);

  // Stand where SMPL-X stands. The rig's origin is MakeHuman's (pelvis at y = +0.056); BEAT2
  // root translations put a standing speaker's model origin about 1.30 m above the floor
  // (speaker 2's mean root height in GestureLSM's shipped statistics is 1.3067 m). Moving the
  // model down so its soles are kSoleDepth below the origin makes BEAT2 clips (and this
  // toolkit's own) stand on y = 0 with the stand-in as they do with SMPL-X. A pure
  // translation: the shape directions above are relative to `anchor` and do not change.
  const double shift = -kSoleDepth - floor;
  m.v_template.col(1).array() += shift;
  m.rest_joints.col(1).array() += shift;

  m.joint_shapedirs.resize(3 * kJ, 2);
  for (int k = 0; k < 2; ++k) {
    const Eigen::Map<const RowMatrixXd> dir(m.shapedirs.col(k).data(), V, 3);
    const RowMatrixXd Jk = m.j_regressor * dir;
    for (int j = 0; j < kJ; ++j) {
      for (int c = 0; c < 3; ++c) m.joint_shapedirs(3 * j + c, k) = Jk(j, c);
    }
  }
  return m;
}

}  // namespace

const BodyModel& standin_body() {
  static const BodyModel model = make_standin();  // built once, thread-safe (C++11 statics)
  return model;
}

}  // namespace sh::body
