// Velocity Verlet's stability limit (model/stability.hpp): the Lanczos estimate against a closed
// form and a dense eigen-decomposition, the Gershgorin bound above it, and `run` refusing a DT
// above the limit (exit 3, before any output) while running one just below it, alone and in an
// ensemble, from the host state the previous run left.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "app/ensemble.hpp"
#include "backend/backend.hpp"
#include "io/errors.hpp"
#include "model/stability.hpp"
#include "support.hpp"

using namespace culsm;
namespace fs = std::filesystem;

namespace {

// A converged Lanczos value is the top eigenvalue to round-off: ~1e-15 per product, growing
// slowly with the iterations; the engine widens its interval by 1e-12 of the Gershgorin bound for
// that (model/stability.cpp). 1e-9 is far above both and far below any modelling difference (the
// geometric term alone moves these values by > 1e-4).
constexpr double kTol = 1e-9;

struct SpringSpec {
  int32_t i, j;
  double k, r0, rc;
};

// A System in memory: positions, 1-based types, per-type masses and prescribed components.
System make_system(int dim, const std::vector<std::array<double, 3>>& x, const std::vector<int32_t>& type,
                   const std::vector<double>& mass, const std::vector<std::array<bool, 3>>& fixed,
                   const std::vector<SpringSpec>& springs) {
  System sys;
  sys.dim = dim;
  sys.ptypes.resize(mass.size());
  for (size_t t = 1; t < mass.size(); ++t) {
    sys.ptypes[t].mass = mass[t];
    sys.ptypes[t].mass_set = true;
    sys.ptypes[t].fixed = fixed[t];
  }
  for (size_t i = 0; i < x.size(); ++i) {
    sys.id.push_back(static_cast<int64_t>(i) + 1);
    sys.type.push_back(type[i]);
    for (int a = 0; a < 3; ++a) {
      sys.x[a].push_back(x[i][a]);
      sys.v[a].push_back(0);
      sys.f[a].push_back(0);
    }
  }
  sys.stypes.resize(2);
  for (const SpringSpec& s : springs) {
    sys.si.push_back(s.i);
    sys.sj.push_back(s.j);
    sys.stype.push_back(1);
    sys.k.push_back(s.k);
    sys.r0.push_back(s.r0);
    sys.cutoff_code.push_back(encode_cutoff(SpringStyle::leb, s.rc));
  }
  return sys;
}

// N free masses m in a line between two fixed walls, springs k at rest length 1:
// omega_max = 2 sqrt(k / m) sin(N pi / (2 (N + 1))).
System chain(int n, double k, double m) {
  std::vector<std::array<double, 3>> x;
  std::vector<int32_t> type;
  std::vector<SpringSpec> springs;
  for (int i = 0; i < n + 2; ++i) {
    x.push_back({static_cast<double>(i), 0, 0});
    type.push_back(i == 0 || i == n + 1 ? 2 : 1);
    if (i > 0) springs.push_back({i - 1, i, k, 1, 1.5});
  }
  return make_system(2, x, type, {0, m, m}, {{}, {false, false, false}, {true, true, false}}, springs);
}

// A deterministic number in [-1, 1) from an integer.
double jitter(uint64_t key) {
  key = (key + 0x9e3779b97f4a7c15ull) * 0xbf58476d1ce4e5b9ull;
  key ^= key >> 29;
  return static_cast<double>(key >> 11) * 0x1.0p-52 - 1;
}

// A small clamped triangular lattice, stretched 1% and jittered so the geometric term matters:
// three masses, three stiffnesses, the left column fixed, the right one fixed in x only, and one
// spring broken for good.
System lattice_2d() {
  const auto lat = test::triangular_lattice(7, 5, 1, 1);
  std::vector<std::array<double, 3>> x;
  std::vector<int32_t> type;
  for (size_t i = 0; i < lat.x.size(); ++i) {
    x.push_back({1.01 * lat.x[i] + 0.01 * jitter(2 * i), 1.01 * lat.y[i] + 0.01 * jitter(2 * i + 1), 0});
    type.push_back(lat.type[i] == 1 ? 1 + static_cast<int32_t>(i % 2) * 3 : lat.type[i]);  // 1, 4 free
  }
  std::vector<SpringSpec> springs;
  for (size_t s = 0; s < lat.springs.size(); ++s)
    springs.push_back({lat.springs[s].first, lat.springs[s].second, 1.0 + 0.5 * static_cast<double>(s % 3), 1, 1.1});
  System sys = make_system(2, x, type, {0, 1, 1.5, 2, 0.3},
                           {{}, {false, false, false}, {true, true, false}, {true, false, false}, {false, false, false}},
                           springs);
  sys.cutoff_code[7] = 0;
  return sys;
}

// A 3D cubic lattice with face diagonals, jittered, the bottom layer fixed.
System lattice_3d() {
  const int n = 4, layers = 3;
  std::vector<std::array<double, 3>> x;
  std::vector<int32_t> type;
  auto index = [&](int i, int j, int l) { return static_cast<int32_t>((l * n + j) * n + i); };
  for (int l = 0; l < layers; ++l)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const uint64_t key = static_cast<uint64_t>(index(i, j, l)) * 3;
        x.push_back({i + 0.02 * jitter(key), j + 0.02 * jitter(key + 1), l + 0.02 * jitter(key + 2)});
        type.push_back(l == 0 ? 2 : 1);
      }
  std::vector<SpringSpec> springs;
  for (int l = 0; l < layers; ++l)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const int32_t p = index(i, j, l);
        if (i + 1 < n) springs.push_back({p, index(i + 1, j, l), 1, 1, 1.2});
        if (j + 1 < n) springs.push_back({p, index(i, j + 1, l), 1, 1, 1.2});
        if (l + 1 < layers) springs.push_back({p, index(i, j, l + 1), 2, 1, 1.2});
        if (i + 1 < n && j + 1 < n) springs.push_back({p, index(i + 1, j + 1, l), 0.5, std::sqrt(2.0), 1.6});
      }
  return make_system(3, x, type, {0, 1, 1}, {{}, {false, false, false}, {true, true, true}}, springs);
}

// Largest eigenvalue of a dense symmetric matrix by cyclic Jacobi rotations.
double jacobi_max_eigenvalue(std::vector<std::vector<double>> a) {
  const size_t n = a.size();
  for (int sweep = 0; sweep < 100; ++sweep) {
    double off = 0, diag = 0;
    for (size_t p = 0; p < n; ++p)
      for (size_t q = 0; q < n; ++q) (p == q ? diag : off) += a[p][q] * a[p][q];
    if (off <= 1e-30 * diag) break;
    for (size_t p = 0; p < n; ++p)
      for (size_t q = p + 1; q < n; ++q) {
        if (a[p][q] == 0) continue;
        const double theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
        const double t = (theta >= 0 ? 1 : -1) / (std::fabs(theta) + std::sqrt(theta * theta + 1));
        const double c = 1 / std::sqrt(t * t + 1), s = t * c;
        for (size_t k = 0; k < n; ++k) {  // columns p, q
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (size_t k = 0; k < n; ++k) {  // rows p, q
          const double apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
      }
  }
  double top = -INFINITY;
  for (size_t p = 0; p < n; ++p) top = std::max(top, a[p][p]);
  return top;
}

// omega_max^2 from the assembled M^-1/2 H M^-1/2 over the free components (written out here
// independently of the engine): H_s = K n n^T + K (1 - R0 / r) (I - n n^T) per intact spring.
double dense_lambda_max(const System& sys, bool geometric = true) {
  const int d = sys.dim;
  std::vector<int64_t> dof(static_cast<size_t>(sys.n() * d), -1);
  int64_t nfree = 0;
  for (int64_t i = 0; i < sys.n(); ++i)
    for (int a = 0; a < d; ++a)
      if (!sys.ptypes[sys.type[i]].fixed[a]) dof[i * d + a] = nfree++;
  std::vector<std::vector<double>> m(static_cast<size_t>(nfree), std::vector<double>(static_cast<size_t>(nfree), 0));
  for (int64_t s = 0; s < sys.m(); ++s) {
    if (is_broken_for_good(sys.cutoff_code[s])) continue;
    const int64_t ends[2] = {sys.si[s], sys.sj[s]};
    double dx[3] = {0, 0, 0}, r = 0;
    for (int a = 0; a < d; ++a) {
      dx[a] = sys.x[a][ends[1]] - sys.x[a][ends[0]];
      r += dx[a] * dx[a];
    }
    r = std::sqrt(r);
    const double g = geometric ? sys.k[s] * (1 - sys.r0[s] / r) : 0;
    for (int p = 0; p < 2; ++p)
      for (int q = 0; q < 2; ++q)
        for (int a = 0; a < d; ++a)
          for (int b = 0; b < d; ++b) {
            const int64_t row = dof[ends[p] * d + a], col = dof[ends[q] * d + b];
            if (row < 0 || col < 0) continue;
            const double nn = dx[a] * dx[b] / (r * r);
            const double block = sys.k[s] * nn + g * ((a == b ? 1 : 0) - nn);
            const double mp = sys.ptypes[sys.type[ends[p]]].mass, mq = sys.ptypes[sys.type[ends[q]]].mass;
            m[row][col] += (p == q ? 1 : -1) * block / std::sqrt(mp * mq);
          }
  }
  return jacobi_max_eigenvalue(m);
}

SharpEstimate sharp_of(const System& sys, real dt = 0, int threads = 1) {
  const StabilityEstimate g = estimate_stability(sys);
  return sharp_stability(sys, g.omega_max * g.omega_max, dt, threads);
}

void expect_brackets(const SharpEstimate& e, double exact, const char* what) {
  EXPECT_LE(e.lambda_lo, exact) << what;
  EXPECT_GE(e.lambda_hi, exact) << what;
  EXPECT_NEAR(e.lambda_lo / exact, 1.0, kTol) << what;
  EXPECT_NEAR(e.lambda_hi / exact, 1.0, kTol) << what;
}

// A clamped lattice from a data file (heavier free particles, the right clamp fixed in x only),
// and the outputs a run of it writes into OUT.
std::string loaded_lattice(const std::string& dir) {
  test::write_lattice(test::triangular_lattice(12, 8, 1, 1), dir + "/lat.data", 3, 1);
  return "read_data " + dir + "/lat.data\nmass 1 1.5\nbond 1 leb 2 1 1.5\nfix 2 0 0 0\nfix 3 0 NULL NULL\n";
}
std::string outputs(const std::string& out) {
  return "thermo 10 " + out + "/thermo.csv\ndump " + out + "/d.%d 10\nrestart " + out + "/r.%d 10\n";
}

double dense_limit_of(const std::string& script) {
  const Session s = test::run_script(script);
  return 2 / std::sqrt(dense_lambda_max(s.sys));
}

std::string num(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

std::string num6(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

std::string run_error(const std::string& script, int* code = nullptr) {
  return test::error_of([&] { test::run_script(script); }, code);
}

}  // namespace

TEST(Stability, LanczosMatchesTheFixedChainClosedForm) {
  for (const int n : {1, 7, 40, 90}) {
    const double k = 1.7, m = 0.6, pi = std::acos(-1.0);
    const double omega = 2 * std::sqrt(k / m) * std::sin(n * pi / (2 * (n + 1)));
    const SharpEstimate e = sharp_of(chain(n, k, m));
    EXPECT_TRUE(e.converged) << n;
    expect_brackets(e, omega * omega, ("chain of " + std::to_string(n)).c_str());
  }
}

TEST(Stability, LongChainNotConvergedStillBracketsTheClosedForm) {
  // 3000 masses: 100 iterations do not resolve the top of the band; the interval still holds it.
  const double pi = std::acos(-1.0), omega = 2 * std::sin(3000 * pi / (2 * 3001));
  const SharpEstimate e = sharp_of(chain(3000, 1, 1));
  EXPECT_FALSE(e.converged);
  EXPECT_EQ(e.iterations, 100);
  EXPECT_LE(e.lambda_lo, omega * omega);
  EXPECT_GE(e.lambda_hi, omega * omega);
  EXPECT_LT(e.lambda_hi / e.lambda_lo - 1, 1e-2);
}

TEST(Stability, LanczosMatchesADenseEigenDecompositionIn2DAnd3D) {
  for (const auto& [sys, name] : {std::pair{lattice_2d(), "2d"}, std::pair{lattice_3d(), "3d"}}) {
    const double exact = dense_lambda_max(sys);
    const SharpEstimate e = sharp_of(sys);
    EXPECT_TRUE(e.converged) << name;
    expect_brackets(e, exact, name);
    // The geometric term is in: leaving it out moves the answer by far more than the tolerance.
    EXPECT_GT(std::fabs(dense_lambda_max(sys, false) / exact - 1), 1e-4) << name;
  }
}

TEST(Stability, GershgorinBoundsTheSharpEstimate) {
  for (const System& sys : {chain(40, 1.7, 0.6), chain(3000, 1, 1), lattice_2d(), lattice_3d()}) {
    const StabilityEstimate g = estimate_stability(sys);
    const SharpEstimate e = sharp_of(sys);
    EXPECT_GE(g.omega_max * g.omega_max, e.lambda_hi);
    EXPECT_LE(g.dt_max, e.dt_stable());
  }
}

TEST(Stability, SameInputSameBitsForAnyThreadCount) {
  const System sys = chain(20000, 1, 1);  // large enough for several reduction blocks
  const SharpEstimate a = sharp_of(sys, 0, 1), b = sharp_of(sys, 0, 2);
  EXPECT_EQ(a.lambda_lo, b.lambda_lo);
  EXPECT_EQ(a.lambda_hi, b.lambda_hi);
  EXPECT_EQ(a.iterations, b.iterations);
}

TEST(Stability, RunAboveTheSharpLimitIsRefusedBeforeAnyOutput) {
  const std::string dir = test::scratch_dir("stability_refused"), out = dir + "/out";
  fs::create_directories(out);
  const double limit = dense_limit_of(loaded_lattice(dir));
  int code = 0;
  const std::string msg = run_error(loaded_lattice(dir) + outputs(out) + "run " + num(1.05 * limit) + " 100\nwrite_data " + out +
                                        "/final.data\n",
                                    &code);
  EXPECT_EQ(code, kExitUnstable) << msg;
  EXPECT_EQ(msg.rfind("test.in:9: run: DT ", 0), 0u) << msg;
  EXPECT_NE(msg.find(" exceeds the stability limit of velocity Verlet, 2/omega_max = " + num6(limit) + " (Lanczos, "),
            std::string::npos)
      << msg;
  EXPECT_NE(msg.find("Lanczos, "), std::string::npos) << msg;
  EXPECT_NE(msg.find("Gershgorin bound 2/omega_max = "), std::string::npos) << msg;
  EXPECT_NE(msg.find("the run is unstable; refused before the first step"), std::string::npos) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  EXPECT_TRUE(fs::is_empty(out)) << "the refused run wrote " << fs::directory_iterator(out)->path();
}

TEST(Stability, RunJustBelowTheSharpLimitRuns) {
  const std::string dir = test::scratch_dir("stability_runs"), out = dir + "/out";
  fs::create_directories(out);
  const std::string setup = loaded_lattice(dir);
  const double limit = dense_limit_of(setup);
  EXPECT_LT(estimate_stability(test::run_script(setup).sys).dt_max, 0.98 * limit);  // Lanczos decides
  test::run_script(setup + outputs(out) + "run " + num(0.98 * limit) + " 100\n");
  EXPECT_EQ(test::read_thermo(out + "/thermo.csv").at("step").back(), 100);
}

TEST(Stability, WithinTheUncertaintyIsRefusedAndSaysSo) {
  // The 3000-mass chain is not converged in 100 iterations: a DT inside the interval is refused.
  const std::string dir = test::scratch_dir("stability_window");
  System sys = chain(3000, 1, 1);
  const SharpEstimate e = sharp_of(sys);
  const double dt = std::sqrt(e.dt_stable() * e.dt_unstable());
  std::string atoms, bonds;
  for (int i = 0; i < 3002; ++i) atoms += std::to_string(i + 1) + " " + (i == 0 || i == 3001 ? "2" : "1") + " " +
                                           std::to_string(i) + " 0 0\n";
  for (int i = 1; i < 3002; ++i) bonds += std::to_string(i) + " 1 " + std::to_string(i) + " " + std::to_string(i + 1) + "\n";
  test::write_file(dir + "/chain.data", "chain\n\n3002 atoms\n3001 bonds\n2 atom types\n1 bond types\n\n-1 3002 xlo xhi\n"
                                        "-1 1 ylo yhi\n-0.5 0.5 zlo zhi\n\nMasses\n\n1 1\n2 1\n\nAtoms # atomic\n\n" +
                                            atoms + "\nBonds\n\n" + bonds);
  int code = 0;
  const std::string msg =
      run_error("read_data " + dir + "/chain.data\nbond 1 leb 1 1 1.5\nfix 2 0 0 0\nrun " + num(dt) + " 10\n", &code);
  EXPECT_EQ(code, kExitUnstable) << msg;
  EXPECT_NE(msg.find(" is within the uncertainty of the stability limit of velocity Verlet, 2/omega_max in ["),
            std::string::npos)
      << msg;
  EXPECT_NE(msg.find("the run may be unstable; refused before the first step"), std::string::npos) << msg;
}

namespace {

// Springs between second neighbours that break in the first step (RC below their length) make the
// lattice 50 times stiffer until then: DT 0.7 is refused before the first run and runs after it,
// if the estimate sees the broken springs the backend reports back.
void expect_second_run_sees_broken_springs(BackendChoice backend) {
  const std::string dir = test::scratch_dir("stability_second_run");
  test::write_lattice(test::triangular_lattice(10, 6, 1, 1), dir + "/lat.data", 3, 2);
  const std::string setup = "read_data " + dir + "/lat.data\ncreate_bonds 1 1 2 1.7 1.75\nbond 1 leb 1 1 1.5\n"
                            "bond 2 leb 50 1.7 1.71\nfix 2 0 0 0\nfix 3 0 0 0\n";
  int code = 0;
  const std::string before = run_error(setup + "run 0.7 10\n", &code);
  EXPECT_EQ(code, kExitUnstable) << before;
  const Session loaded = test::run_script(setup);
  const int64_t second = std::count(loaded.sys.stype.begin(), loaded.sys.stype.end(), 2);
  EXPECT_GT(second, 20);
  const Session s = test::run_script(setup + "run 0.01 1\nrun 0.7 10\n", backend);
  EXPECT_EQ(s.sys.step, 11);
  int64_t broken = 0;
  for (int64_t k = 0; k < s.sys.m(); ++k) broken += is_broken_for_good(s.sys.cutoff_code[k]);
  EXPECT_EQ(broken, second);
}

}  // namespace

TEST(Stability, SecondRunSeesTheSpringsTheFirstBrokeCpu) {
  expect_second_run_sees_broken_springs(BackendChoice::cpu);
}

TEST(Stability, SecondRunSeesTheSpringsTheFirstBrokeGpu) {
  if (!(cuda_compiled() && cuda_device_count() > 0)) GTEST_SKIP() << "no CUDA device";
  expect_second_run_sees_broken_springs(BackendChoice::cuda);
}

TEST(Stability, RefusedEnsembleSceneFailsAloneAndTheOthersRun) {
  const std::string root = test::scratch_dir("stability_ensemble");
  std::string list;
  double limit = 0;
  for (int k = 0; k < 3; ++k) {
    const std::string dir = root + "/scene" + std::to_string(k), out = dir + "/out";
    fs::create_directories(out);
    const std::string setup = loaded_lattice(dir);
    if (k == 0) limit = dense_limit_of(setup);
    test::write_file(dir + "/in", setup + outputs(out) + "run " + num((k == 1 ? 1.05 : 0.5) * limit) + " 40\n");
    list += dir + "/in\n";
  }
  test::write_file(root + "/list", list);
  Options opt;
  opt.backend = BackendChoice::cpu;
  opt.threads = 1;
  opt.quiet = true;
  EXPECT_EQ(run_ensemble(opt, root + "/list"), kExitUnstable);
  EXPECT_TRUE(fs::is_empty(root + "/scene1/out"));
  for (const char* ok : {"/scene0/out/thermo.csv", "/scene2/out/thermo.csv"})
    EXPECT_EQ(test::read_thermo(root + ok).at("step").back(), 40) << ok;
}
