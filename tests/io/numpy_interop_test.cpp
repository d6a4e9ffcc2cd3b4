// npy/npz against real numpy (Debian's python3-numpy at /usr/bin/python3): files numpy writes
// read correctly here, and files written here load in numpy with the same values.
// Each test skips when numpy is absent.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <sstream>

#include "io_test_util.h"
#include "sh/io/npy.h"

namespace sh::io {
namespace {

using test::run_python;

// Writes stored and compressed npz files with every dtype the reader supports, Fortran
// arrays, strings and a pickled object, plus single .npy files.
const char* kMakeFixtures = R"PY(
import sys, numpy as np
out = sys.argv[1]
arrays = dict(
    f4=(np.arange(12, dtype='<f4').reshape(3, 4) * 0.5 - 1),
    f8=np.arange(24, dtype='<f8').reshape(2, 3, 4) / 7.0,
    i4=np.array([-2147483648, -1, 0, 2147483647], dtype='<i4'),
    i8=np.array([[-(2**62), 5], [7, 2**53 + 2]], dtype='<i8'),
    b1=np.array([True, False, True, True]),
    u1=np.array([0, 1, 254, 255], dtype='|u1'),
    fortran2=np.asfortranarray(np.arange(6, dtype='<f8').reshape(2, 3)),
    fortran3=np.asfortranarray(np.arange(24, dtype='<i4').reshape(2, 3, 4)),
    text=np.array('smplx2020'),
    names=np.array(['pelvis', 'left_hip', 'jaw']),
    unicode=np.array('Grüße 😀'),
    scalar_f=np.float64(2.5),
    scalar_i=np.int64(30),
    empty=np.zeros((0, 3), dtype='<f4'),
    obj=np.array({'pelvis': 0, 'jaw': 22}, dtype=object),
)
np.savez(out + '/stored.npz', **arrays)
np.savez_compressed(out + '/compressed.npz', **arrays)
np.save(out + '/fortran.npy', np.asfortranarray(np.arange(12, dtype='<f4').reshape(3, 4)))
np.save(out + '/bigendian.npy', np.arange(3, dtype='>f8'))
with open(out + '/v2.npy', 'wb') as f:
    np.lib.format.write_array(f, np.arange(5, dtype='<i8'), version=(2, 0))
with open(out + '/v3.npy', 'wb') as f:
    np.lib.format.write_array(f, np.array(['ä', 'b']), version=(3, 0))
print('ok')
)PY";

void check_fixture(const NpzFile& npz) {
  SCOPED_TRACE(npz.path);
  ASSERT_TRUE(npz.has("f4"));
  const NpyArray& f4 = npz.at("f4");
  EXPECT_EQ(f4.dtype, DType::kF4);
  EXPECT_EQ(f4.shape, (std::vector<int64_t>{3, 4}));
  const std::vector<double> f4v = f4.to_doubles();
  for (int i = 0; i < 12; ++i) EXPECT_EQ(f4v[i], i * 0.5 - 1);

  const std::vector<double> f8v = npz.at("f8").to_doubles();
  ASSERT_EQ(f8v.size(), 24u);
  for (int i = 0; i < 24; ++i) EXPECT_EQ(f8v[i], i / 7.0);
  EXPECT_EQ(npz.at("f8").shape, (std::vector<int64_t>{2, 3, 4}));

  EXPECT_EQ(npz.at("i4").dtype, DType::kI4);
  EXPECT_EQ(npz.at("i4").to_doubles(), (std::vector<double>{-2147483648.0, -1, 0, 2147483647.0}));
  const NpyArray& i8 = npz.at("i8");
  EXPECT_EQ(i8.dtype, DType::kI8);
  int64_t last = 0;
  std::memcpy(&last, i8.data.data() + 3 * 8, 8);
  EXPECT_EQ(last, (int64_t(1) << 53) + 2);  // exact, not through double
  EXPECT_EQ(i8.to_doubles()[0], -std::ldexp(1.0, 62));

  EXPECT_EQ(npz.at("b1").dtype, DType::kBool);
  EXPECT_EQ(npz.at("b1").to_doubles(), (std::vector<double>{1, 0, 1, 1}));
  EXPECT_EQ(npz.at("u1").dtype, DType::kU1);
  EXPECT_EQ(npz.at("u1").to_doubles(), (std::vector<double>{0, 1, 254, 255}));

  // Fortran arrays come out in C order.
  EXPECT_EQ(npz.at("fortran2").shape, (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(npz.at("fortran2").to_doubles(), (std::vector<double>{0, 1, 2, 3, 4, 5}));
  const std::vector<double> f3 = npz.at("fortran3").to_doubles();
  for (int i = 0; i < 24; ++i) EXPECT_EQ(f3[i], i);

  EXPECT_EQ(npz.at("text").to_string(), "smplx2020");
  EXPECT_TRUE(npz.at("text").shape.empty());
  EXPECT_EQ(npz.at("names").to_strings(), (std::vector<std::string>{"pelvis", "left_hip", "jaw"}));
  EXPECT_EQ(npz.at("names").item_size, 4 * 8);  // '<U8'
  EXPECT_EQ(npz.at("unicode").to_string(), "Grüße 😀");
  EXPECT_EQ(npz.at("scalar_f").to_scalar(), 2.5);
  EXPECT_EQ(npz.at("scalar_i").to_scalar(), 30);
  EXPECT_EQ(npz.at("empty").shape, (std::vector<int64_t>{0, 3}));
  EXPECT_EQ(npz.at("empty").size(), 0);

  EXPECT_FALSE(npz.has("obj"));
  ASSERT_EQ(npz.warnings.size(), 1u);
  EXPECT_NE(npz.warnings[0].find("obj"), std::string::npos);
  EXPECT_NE(npz.warnings[0].find("pickled"), std::string::npos);
}

TEST(IoNumpy, ReadsWhatNumpyWrites) {
  SH_REQUIRE_NUMPY();
  const auto dir = sh::testing::temp_dir("numpy_fixtures");
  const auto made = run_python(kMakeFixtures, {dir.string()});
  ASSERT_EQ(made.exit_code, 0) << made.err;
  ASSERT_EQ(made.out, "ok\n");
  check_fixture(read_npz(dir / "stored.npz"));
  check_fixture(read_npz(dir / "compressed.npz"));

  const NpyArray fortran = read_npy(dir / "fortran.npy");
  EXPECT_EQ(fortran.shape, (std::vector<int64_t>{3, 4}));
  const std::vector<double> fv = fortran.to_doubles();
  for (int i = 0; i < 12; ++i) EXPECT_EQ(fv[i], i);
  EXPECT_SH_ERROR(read_npy(dir / "bigendian.npy"), (dir / "bigendian.npy").string(), "big-endian");
  EXPECT_EQ(read_npy(dir / "v2.npy").to_doubles(), (std::vector<double>{0, 1, 2, 3, 4}));
  EXPECT_EQ(read_npy(dir / "v3.npy").to_strings(), (std::vector<std::string>{"ä", "b"}));
}

TEST(IoNumpy, ObjectMemberAloneIsAnErrorForReadNpy) {
  SH_REQUIRE_NUMPY();
  const auto dir = sh::testing::temp_dir("numpy_object");
  const auto made = run_python("import sys, numpy as np\n"
                               "np.save(sys.argv[1], np.array({'a': 1}, dtype=object), allow_pickle=True)\n",
                               {(dir / "o.npy").string()});
  ASSERT_EQ(made.exit_code, 0) << made.err;
  EXPECT_SH_ERROR(read_npy(dir / "o.npy"), (dir / "o.npy").string(), "pickled");
}

// The checker loads our files with numpy and compares against the same formulas.
const char* kCheckOurs = R"PY(
import sys, numpy as np
path = sys.argv[1]
z = np.load(path, allow_pickle=False)
assert sorted(z.files) == ['b1', 'f4', 'f8', 'i4', 'i8', 'name', 'rate', 'u1'], z.files
assert z['f4'].dtype == np.dtype('<f4') and z['f4'].shape == (3, 4)
assert np.array_equal(z['f4'], np.arange(12, dtype='<f4').reshape(3, 4) * 0.25)
assert z['f8'].dtype == np.dtype('<f8') and z['f8'].shape == (2, 3, 4)
assert np.array_equal(z['f8'], np.arange(24).reshape(2, 3, 4) / 8.0)
assert z['i4'].dtype == np.dtype('<i4') and list(z['i4']) == [-5, 0, 7]
assert z['i8'].dtype == np.dtype('<i8') and list(z['i8']) == [1 << 40, -3]
assert z['b1'].dtype == np.dtype('bool') and list(z['b1']) == [True, False, True]
assert z['u1'].dtype == np.dtype('uint8') and list(z['u1']) == [3, 200]
assert z['name'].dtype.kind == 'U' and z['name'].shape == () and str(z['name']) == 'neutral ä', repr(z['name'])
assert z['rate'].shape == () and int(z['rate']) == 30
print('ok')
)PY";

TEST(IoNumpy, NumpyReadsWhatWeWrite) {
  SH_REQUIRE_NUMPY();
  const auto dir = sh::testing::temp_dir("numpy_reads_ours");
  NpzMembers m;
  std::vector<double> f4(12), f8(24);
  for (int i = 0; i < 12; ++i) f4[i] = i * 0.25;
  for (int i = 0; i < 24; ++i) f8[i] = i / 8.0;
  m["f4"] = make_array(f4, {3, 4}, DType::kF4);
  m["f8"] = make_array(f8, {2, 3, 4}, DType::kF8);
  m["i4"] = make_vector({-5, 0, 7}, DType::kI4);
  m["i8"] = make_vector({std::ldexp(1.0, 40), -3}, DType::kI8);
  m["b1"] = make_vector({1, 0, 1}, DType::kBool);
  m["u1"] = make_vector({3, 200}, DType::kU1);
  m["name"] = make_string("neutral ä");
  m["rate"] = make_scalar(30);
  for (bool compressed : {false, true}) {
    const auto path = dir / (compressed ? "c.npz" : "s.npz");
    write_npz(path, m, compressed);
    const auto r = run_python(kCheckOurs, {path.string()});
    EXPECT_EQ(r.exit_code, 0) << (compressed ? "compressed: " : "stored: ") << r.err;
    EXPECT_EQ(r.out, "ok\n");
  }
  // An empty archive and a single .npy.
  write_npz(dir / "empty.npz", {});
  const auto e = run_python("import sys, numpy as np\nassert np.load(sys.argv[1]).files == []\n",
                            {(dir / "empty.npz").string()});
  EXPECT_EQ(e.exit_code, 0) << e.err;
  write_npy(dir / "a.npy", m["f8"]);
  const auto a = run_python("import sys, numpy as np\n"
                            "a = np.load(sys.argv[1])\n"
                            "assert a.shape == (2, 3, 4) and np.array_equal(a, np.arange(24).reshape(2, 3, 4) / 8)\n",
                            {(dir / "a.npy").string()});
  EXPECT_EQ(a.exit_code, 0) << a.err;
}

TEST(IoNumpy, RealBeat2MatchesNumpy) {
  SH_REQUIRE_NUMPY();
  SH_REQUIRE_SHARED(path, "beat2-sample/2_scott_0_1_1.npz");
  const NpzFile npz = read_npz(path);
  // numpy prints chosen elements with full precision; ours must agree bit for bit.
  const auto r = run_python("import sys, numpy as np\n"
                            "z = np.load(sys.argv[1])\n"
                            "print(repr(float(z['poses'][100, 3])), repr(float(z['trans'][1905, 1])),\n"
                            "      repr(float(z['betas'][7])), repr(float(z['expressions'][999, 42])),\n"
                            "      repr(float(z['poses'].astype(np.float64).sum())))\n",
                            {path.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream in(r.out);
  double p, t, b, x, sum;
  in >> p >> t >> b >> x >> sum;
  ASSERT_FALSE(in.fail()) << r.out;
  EXPECT_EQ(npz.at("poses").to_matrix()(100, 3), p);
  EXPECT_EQ(npz.at("trans").to_matrix()(1905, 1), t);
  EXPECT_EQ(npz.at("betas").to_doubles()[7], b);
  EXPECT_EQ(npz.at("expressions").to_matrix()(999, 42), x);
  double ours = 0;
  for (double v : npz.at("poses").to_doubles()) ours += v;
  EXPECT_NEAR(ours, sum, 1e-9 * std::max(1.0, std::abs(sum)));
}

}  // namespace
}  // namespace sh::io
