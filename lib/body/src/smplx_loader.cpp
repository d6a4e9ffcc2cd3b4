// Loading the user's SMPL-X npz (body-data-mocap.md 1.1): every key the forward model needs is
// checked for presence, shape and finite values before anything is computed from it, and each
// problem is an sh::Error naming the file and the key. Members the toolkit does not use
// (landmarks, UVs, pickled name dicts) are ignored.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "sh/body/model.h"
#include "sh/core/error.h"
#include "sh/io/npy.h"

namespace sh::body {
namespace {

constexpr int kJ = motion::kNumJoints;
constexpr int kPoseFeatures = 9 * (kJ - 1);  // 486
// The shape space of v1.1 (2020) files; v1.0 files hold 10 shape + 10 expression columns.
constexpr int kShapeSpace = 300;
constexpr int kExprSpace = 100;
constexpr int kShapeSpaceV10 = 10;
constexpr int kExprSpaceV10 = 10;

std::string shape_string(const std::vector<int64_t>& shape) {
  std::ostringstream s;
  s << "(";
  for (std::size_t i = 0; i < shape.size(); ++i) s << (i ? ", " : "") << shape[i];
  if (shape.size() == 1) s << ",";
  s << ")";
  return s.str();
}

struct Reader {
  std::string path;
  const io::NpzFile& npz;

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw Error(path, "array '" + key + "' " + problem);
  }

  const io::NpyArray& get(const std::string& key) const {
    if (!npz.has(key)) {
      throw Error(path, "missing array '" + key + "' (not an SMPL-X model file?)");
    }
    const io::NpyArray& a = npz.members.at(key);
    if (a.dtype == io::DType::kUnicode) fail(key, "holds strings, expected numbers");
    return a;
  }

  void expect_shape(const std::string& key, const io::NpyArray& a,
                    const std::vector<int64_t>& shape, const std::string& expected) const {
    bool ok = a.shape.size() == shape.size();
    for (std::size_t i = 0; ok && i < shape.size(); ++i)
      ok = shape[i] < 0 || a.shape[i] == shape[i];
    if (!ok) fail(key, "has shape " + shape_string(a.shape) + ", expected " + expected);
  }

  // Element access to a numeric array in C order, as doubles: float arrays are read in
  // place (a model file is ~300 MB of floats; no second copy), other dtypes via to_doubles().
  struct Values {
    const uint8_t* raw = nullptr;
    io::DType type = io::DType::kF8;
    std::vector<double> converted;
    double operator[](int64_t i) const {
      if (type == io::DType::kF4) {
        float f;
        std::memcpy(&f, raw + 4 * i, 4);
        return f;
      }
      if (type == io::DType::kF8) {
        double d;
        std::memcpy(&d, raw + 8 * i, 8);
        return d;
      }
      return converted[static_cast<std::size_t>(i)];
    }
  };

  // Checks every value is finite and gives access to them.
  Values view(const std::string& key, const io::NpyArray& a) const {
    Values v;
    v.raw = a.data.data();
    v.type = a.dtype;
    if (a.dtype != io::DType::kF4 && a.dtype != io::DType::kF8) v.converted = a.to_doubles();
    const int64_t n = a.size();
    for (int64_t i = 0; i < n; ++i) {
      if (!std::isfinite(v[i])) {
        fail(key, "has a non-finite value (NaN or infinity) at flat index " + std::to_string(i));
      }
    }
    return v;
  }

  std::vector<double> values(const std::string& key, const io::NpyArray& a) const {
    const Values v = view(key, a);
    std::vector<double> out(static_cast<std::size_t>(a.size()));
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = v[static_cast<int64_t>(i)];
    return out;
  }

  // Columns [c0, c0 + n) of the array seen as a C-order (rows x K) matrix (or, `transposed`,
  // as K x rows), into a column-major matrix. The copy goes in blocks of rows so that both
  // the reads (row-major) and the writes (column-major) stay within a few cache lines.
  Eigen::MatrixXd columns(const std::string& key, const io::NpyArray& a, Eigen::Index rows,
                          Eigen::Index K, Eigen::Index c0, Eigen::Index n,
                          bool transposed = false) const {
    const Values v = view(key, a);
    Eigen::MatrixXd out(rows, n);
    if (transposed) {
      for (Eigen::Index k = 0; k < n; ++k) {
        for (Eigen::Index r = 0; r < rows; ++r) out(r, k) = v[(c0 + k) * rows + r];
      }
      return out;
    }
    constexpr Eigen::Index kBlock = 64;
    for (Eigen::Index r0 = 0; r0 < rows; r0 += kBlock) {
      const Eigen::Index r1 = std::min(rows, r0 + kBlock);
      for (Eigen::Index k = 0; k < n; ++k) {
        for (Eigen::Index r = r0; r < r1; ++r) out(r, k) = v[r * K + c0 + k];
      }
    }
    return out;
  }
};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string gender_of(const io::NpzFile& npz, const std::filesystem::path& path) {
  if (npz.has("gender") && npz.members.at("gender").dtype == io::DType::kUnicode) {
    const std::string g = lower(npz.members.at("gender").to_string());
    if (g == "neutral" || g == "male" || g == "female") return g;
  }
  // SMPLX_FEMALE.npz, smplx_male_2020.npz...: "female" contains "male", so test it first.
  const std::string name = lower(path.filename().string());
  if (name.find("female") != std::string::npos) return "female";
  if (name.find("male") != std::string::npos) return "male";
  return "neutral";
}

// (rows x cols) C-order values -> sparse, dropping exact zeros (the dense npz regressor is
// mostly zeros; a zero weight contributes nothing to skinning).
Eigen::SparseMatrix<double, Eigen::RowMajor> sparse_from(const std::vector<double>& v, int rows,
                                                         int cols) {
  std::vector<Eigen::Triplet<double>> t;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const double x = v[static_cast<std::size_t>(r) * cols + c];
      if (x != 0.0) t.emplace_back(r, c, x);
    }
  }
  Eigen::SparseMatrix<double, Eigen::RowMajor> m(rows, cols);
  m.setFromTriplets(t.begin(), t.end());
  return m;
}

}  // namespace

BodyModel load_smplx(const std::filesystem::path& path, const SmplxOptions& options) {
  const io::NpzFile npz = io::read_npz(path);
  const Reader in{path.string(), npz};
  BodyModel m;
  m.name = path.string();
  m.gender = gender_of(npz, path);
  m.flat_hand_mean = options.flat_hand_mean;

  // v_template (V, 3) fixes V for everything else.
  const io::NpyArray& vt = in.get("v_template");
  in.expect_shape("v_template", vt, {-1, 3}, "(V, 3)");
  const int V = static_cast<int>(vt.shape[0]);
  if (V == 0) in.fail("v_template", "has no vertices");
  const std::string Vs = std::to_string(V);
  {
    const std::vector<double> v = in.values("v_template", vt);
    m.v_template = Eigen::Map<const RowMatrixXd>(v.data(), V, 3);
  }

  // f (F, 3) vertex indices.
  {
    const io::NpyArray& f = in.get("f");
    in.expect_shape("f", f, {-1, 3}, "(F, 3)");
    const std::vector<double> v = in.values("f", f);
    const int F = static_cast<int>(f.shape[0]);
    m.faces.resize(F, 3);
    for (int i = 0; i < 3 * F; ++i) {
      const double x = v[static_cast<std::size_t>(i)];
      if (x < 0 || x >= V || x != std::floor(x)) {
        in.fail("f", "has vertex index " + std::to_string(x) + " at face " + std::to_string(i / 3) +
                         ", outside 0.." + std::to_string(V - 1));
      }
      m.faces(i / 3, i % 3) = static_cast<int>(x);
    }
  }

  // kintree_table (2, 55): row 0 parents (the root stored as 2^32 - 1, or -1), row 1 ids.
  {
    const io::NpyArray& k = in.get("kintree_table");
    in.expect_shape("kintree_table", k, {2, kJ}, "(2, 55)");
    const std::vector<double> v = in.values("kintree_table", k);
    for (int j = 0; j < kJ; ++j) {
      double parent = v[static_cast<std::size_t>(j)];
      if (parent == 4294967295.0) parent = -1;
      if (parent != motion::kParents[j]) {
        in.fail("kintree_table", "gives joint " + std::to_string(j) + " (" +
                                     std::string(motion::kJointNames[j]) + ") the parent " +
                                     std::to_string(static_cast<long long>(parent)) +
                                     ", SMPL-X has " + std::to_string(motion::kParents[j]));
      }
      if (v[static_cast<std::size_t>(kJ + j)] != j) {
        in.fail("kintree_table", "row 1 (joint ids) has " +
                                     std::to_string(static_cast<long long>(v[kJ + j])) +
                                     " at column " + std::to_string(j));
      }
    }
  }

  // shapedirs (V, 3, K): shape columns then expression columns; which columns are which
  // depends on the file version, decided as the reference layer does.
  {
    const io::NpyArray& s = in.get("shapedirs");
    in.expect_shape("shapedirs", s, {V, 3, -1}, "(" + Vs + ", 3, K)");
    const int K = static_cast<int>(s.shape[2]);
    const int want_expr = std::clamp(options.num_expressions, 0, kExprSpace);
    int shape_space, expr_begin, expr_space;
    if (K < kShapeSpace + want_expr) {  // v1.0: 10 shape + 10 expression columns
      shape_space = std::min(K, kShapeSpaceV10);
      expr_begin = kShapeSpaceV10;
      expr_space = std::clamp(K - kShapeSpaceV10, 0, kExprSpaceV10);
    } else {  // v1.1: 300 + 100
      shape_space = kShapeSpace;
      expr_begin = kShapeSpace;
      expr_space = std::min(K - kShapeSpace, kExprSpace);
    }
    const int nb = std::clamp(options.num_betas, 0, shape_space);
    const int ne = std::min(want_expr, expr_space);
    m.shapedirs = in.columns("shapedirs", s, 3 * V, K, 0, nb);
    m.exprdirs = in.columns("shapedirs", s, 3 * V, K, expr_begin, ne);
  }

  // posedirs: (V, 3, 486) as released; a flattened (3V, 486) or its transpose (486, 3V)
  // is accepted too (unambiguous unless 3V == 486).
  {
    const io::NpyArray& p = in.get("posedirs");
    const std::string expected = "(" + Vs + ", 3, 486)";
    if (p.ndim() == 3) {
      in.expect_shape("posedirs", p, {V, 3, kPoseFeatures}, expected);
      m.posedirs = in.columns("posedirs", p, 3 * V, kPoseFeatures, 0, kPoseFeatures);
    } else if (p.ndim() == 2 && p.shape[0] == 3 * V && p.shape[1] == kPoseFeatures) {
      m.posedirs = in.columns("posedirs", p, 3 * V, kPoseFeatures, 0, kPoseFeatures);
    } else if (p.ndim() == 2 && p.shape[0] == kPoseFeatures && p.shape[1] == 3 * V) {
      m.posedirs = in.columns("posedirs", p, 3 * V, kPoseFeatures, 0, kPoseFeatures, true);
    } else {
      in.fail("posedirs", "has shape " + shape_string(p.shape) + ", expected " + expected);
    }
  }

  // J_regressor (55, V), weights (V, 55): dense in the npz, kept sparse.
  {
    const io::NpyArray& r = in.get("J_regressor");
    in.expect_shape("J_regressor", r, {kJ, V}, "(55, " + Vs + ")");
    m.j_regressor = sparse_from(in.values("J_regressor", r), kJ, V);
    for (int j = 0; j < kJ; ++j) {
      if (m.j_regressor.row(j).nonZeros() == 0) {
        in.fail("J_regressor", "row " + std::to_string(j) + " (" +
                                   std::string(motion::kJointNames[j]) + ") is all zeros");
      }
    }
  }
  {
    const io::NpyArray& w = in.get("weights");
    in.expect_shape("weights", w, {V, kJ}, "(" + Vs + ", 55)");
    const std::vector<double> v = in.values("weights", w);
    // Skinning weights are a partition of unity; a row that is not would scale or shear
    // that vertex in every pose, which is a broken file, not a pose.
    for (int i = 0; i < V; ++i) {
      double sum = 0;
      for (int j = 0; j < kJ; ++j) sum += v[static_cast<std::size_t>(i) * kJ + j];
      if (std::abs(sum - 1.0) > 1e-3) {
        in.fail("weights",
                "row " + std::to_string(i) + " sums to " + std::to_string(sum) + ", expected 1");
      }
    }
    m.weights = sparse_from(v, V, kJ);
  }

  // Mean hand poses (45,); the PCA bases are optional and only checked.
  for (const auto& [key, dst] : {std::pair{"hands_meanl", &m.hands_mean_left},
                                 std::pair{"hands_meanr", &m.hands_mean_right}}) {
    const io::NpyArray& h = in.get(key);
    in.expect_shape(key, h, {45}, "(45,)");
    const std::vector<double> v = in.values(key, h);
    *dst = Eigen::Map<const Eigen::VectorXd>(v.data(), 45);
  }
  for (const char* key : {"hands_componentsl", "hands_componentsr"}) {
    if (!npz.has(key)) continue;
    const io::NpyArray& h = in.get(key);
    in.expect_shape(key, h, {-1, 45}, "(N, 45)");
    if (h.shape[0] > 45)
      in.fail(key, "has " + std::to_string(h.shape[0]) + " components, at most 45");
    in.view(key, h);  // only checked: the toolkit takes full hand poses
  }

  // Skeleton for betas = 0 and its shape directions, regressed once here so that FK needs
  // no mesh.
  m.rest_joints = m.j_regressor * m.v_template;
  m.joint_shapedirs.resize(3 * kJ, m.shapedirs.cols());
  for (int k = 0; k < m.shapedirs.cols(); ++k) {
    const Eigen::Map<const RowMatrixXd> dir(m.shapedirs.col(k).data(), V, 3);
    const RowMatrixXd Jk = m.j_regressor * dir;
    for (int j = 0; j < kJ; ++j) {
      for (int c = 0; c < 3; ++c) m.joint_shapedirs(3 * j + c, k) = Jk(j, c);
    }
  }
  return m;
}

BodyModel load_body(const std::filesystem::path& path, const SmplxOptions& options) {
  if (path.empty()) {
    BodyModel m = standin_body();
    m.flat_hand_mean = options.flat_hand_mean;
    return m;
  }
  return load_smplx(path, options);
}

}  // namespace sh::body
