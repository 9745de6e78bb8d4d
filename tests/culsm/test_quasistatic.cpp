// Minimisation (FIRE) and quasi-static loading: equilibria against closed forms, the strength of
// a perfect lattice against its springs' limit, and the engine's guarantees (same bits for any
// thread count and step, bitwise resume, halt on the curve, honest stops).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "io/data_file.hpp"
#include "support.hpp"

using namespace culsm;

namespace {

std::string num(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

// A chain of n springs (K = 1, R0 = 1) along x from a held particle (type 2) to one pulled by
// `stretch` in total (type 3), the free particles placed unevenly so that nothing is at rest.
std::string chain(const std::string& dir, int n) {
  std::ostringstream d;
  d.precision(17);
  d << "chain\n\n" << n + 1 << " atoms\n" << n << " bonds\n3 atom types\n1 bond types\n\n-1 " << 2 * n
    << " xlo xhi\n-1 1 ylo yhi\n-0.5 0.5 zlo zhi\n\nMasses\n\n1 1\n2 1\n3 1\n\nAtoms # bond\n\n";
  for (int k = 0; k <= n; ++k)
    d << k + 1 << " 1 " << (k == 0 ? 2 : k == n ? 3 : 1) << ' ' << k + (k % 3 == 1 ? 0.2 : -0.1) * (k > 0 && k < n)
      << " 0 0\n";
  d << "\nBonds\n\n";
  for (int k = 0; k < n; ++k) d << k + 1 << " 1 " << k + 1 << ' ' << k + 2 << '\n';
  test::write_file(dir + "/chain.data", d.str());
  return dir + "/chain.data";
}

// The uniaxial lattice: an nx x ny triangular lattice (spacing 1) held by its first and last
// particle of every row. The grips move affinely, each at a speed equal to its x (types 2, 4 on
// the left, 3, 5 on the right, even and odd rows), with y free and no spring between two grip
// particles, so the affine state (horizontal springs at stretch 1 + strain, the others at rest
// length, rows contracted) is the exact equilibrium at every load: E = 2K/sqrt(3), nu -> 1/3.
// (A grip particle of an even row hangs on its horizontal spring alone, so its y is soft: the
// transverse strain is measured on the free particles.)
struct Uniaxial {
  std::string data, fixes;
  double gauge = 0, width = 0;
};

Uniaxial uniaxial_lattice(const std::string& dir, int nx, int ny) {
  test::Lattice lat = test::triangular_lattice(nx, ny, 1, 1);
  for (size_t k = 0; k < lat.type.size(); ++k)
    if ((k / nx) % 2 == 1 && lat.type[k] != 1) lat.type[k] += 2;  // odd rows' grips: 4 and 5
  std::vector<std::pair<int, int>> springs;
  for (const auto& s : lat.springs)
    if (lat.type[s.first] == 1 || lat.type[s.second] == 1) springs.push_back(s);
  lat.springs = springs;
  Uniaxial u;
  u.data = dir + "/uniaxial.data";
  test::write_lattice(lat, u.data, 5);
  u.fixes = "fix 2 0 NULL 0\nfix 4 0.5 NULL 0\nfix 3 " + num(nx - 1) + " NULL 0\nfix 5 " + num(nx - 0.5) + " NULL 0\n";
  u.gauge = nx - 1;  // dx_3 / gauge is the strain
  u.width = ny * std::sqrt(3.0) / 2;
  return u;
}

// Nominal stress on the right grips (tension positive) and the strain, per thermo row.
std::vector<std::pair<double, double>> curve(const std::map<std::string, std::vector<double>>& th, const Uniaxial& u) {
  std::vector<std::pair<double, double>> out;
  for (size_t r = 0; r < th.at("step").size(); ++r)
    out.emplace_back(th.at("dx_3")[r] / u.gauge, -(th.at("fx_3")[r] + th.at("fx_5")[r]) / u.width);
  return out;
}

}  // namespace

TEST(Minimize, ChainUnderPrescribedEndsHasUniformStretch) {
  // Equilibrium of a chain: every spring at the mean length (n + stretch) / n, reaction K (that - 1).
  const std::string dir = test::scratch_dir("min_chain");
  const int n = 12;
  const Session s = test::run_script("read_data " + chain(dir, n) + "\nbond 1 leb 1 1 2\nfix 2 0 0 0\nfix 3 1.5 0 0\n"
                                     "quasistatic 1 1 1e-12 100000\nwrite_data " + dir + "/out.data\n");
  const System out = read_data_file(dir + "/out.data");
  const double length = (n + 1.5) / n;
  for (int k = 1; k <= n; ++k) EXPECT_NEAR(out.x[0][k] - out.x[0][k - 1], length, 1e-11) << "spring " << k;
  for (int k = 0; k <= n; ++k) EXPECT_EQ(out.x[1][k], 0.0);  // nothing pushes off the axis
  EXPECT_EQ(s.sys.step, 1);
}

TEST(Minimize, RelaxesToRestWithoutLoadAndReportsItsStop) {
  const std::string dir = test::scratch_dir("min_rest");
  const std::string data = chain(dir, 8);
  const Session s = test::run_script("read_data " + data + "\nbond 1 leb 1 1 2\nfix 2 0 0 0\nfix 3 0 0 0\n"
                                     "minimize 1e-12 100000\nwrite_data " + dir + "/out.data\n");
  const System out = read_data_file(dir + "/out.data");
  for (int k = 1; k <= 8; ++k) EXPECT_NEAR(out.x[0][k] - out.x[0][k - 1], 1.0, 1e-12);
  for (const double v : s.sys.v[0]) EXPECT_EQ(v, 0.0);  // at rest, not at FIRE's last velocity
  EXPECT_EQ(s.sys.step, 0);  // minimisation is no time step
}

TEST(Quasistatic, UnconvergedRelaxationIsFlaggedInTheRow) {
  const std::string dir = test::scratch_dir("qs_maxiter");
  const std::string data = chain(dir, 20);
  test::run_script("read_data " + data + "\nbond 1 leb 1 1 2\nfix 2 0 0 0\nfix 3 0.1 0 0\nthermo 1 " + dir +
                   "/t.csv\nquasistatic 1 2 1e-12 3\n");
  const auto th = test::read_thermo(dir + "/t.csv");
  ASSERT_EQ(th.at("step").size(), 3u);
  EXPECT_EQ(th.at("converged")[0], 1.0);  // the initial row: nothing was relaxed
  for (size_t r = 1; r < 3; ++r) {
    EXPECT_EQ(th.at("converged")[r], 0.0);
    EXPECT_EQ(th.at("iterations")[r], 3.0);
    EXPECT_GT(th.at("fmax")[r], 1e-12);
  }
}

TEST(Quasistatic, PerfectLatticeHasTheAnalyticModulusPoissonRatioAndStrength) {
  // Uniaxial tension of the uniaxial lattice: stress = 2K/sqrt(3) strain exactly (the horizontal
  // springs carry the load, linear in their stretch), so E is checked to 1e-6 (FTOL's share of
  // the reaction: 1e-10 per particle over 10 rows of 0.01-0.02 force); the transverse strain of
  // the rows is exact in the diagonals' rest length, (1 + ex)^2 / 4 + 3 (1 + ey)^2 / 4 = 1, so nu
  // at 0.1% strain is 1/3 within 0.05%; the lattice first breaks in the increment whose strain
  // passes (RC - R0) / R0 = 0.02, so the strength is E 0.02 within one increment's stress.
  const std::string dir = test::scratch_dir("qs_uniaxial");
  const Uniaxial u = uniaxial_lattice(dir, 24, 10);
  // Increments of 3e-4 do not land on 0.02: the spring's limit is not met with equality.
  const double K = 1, ef = 0.02, de = 3e-4, E = 2 * K / std::sqrt(3.0);
  test::run_script("read_data " + u.data + "\nbond 1 leb 1 1 1.02\n" + u.fixes + "thermo 1 " + dir +
                   "/t.csv\nquasistatic " + num(de) + " 4 1e-10 100000\nwrite_data " + dir + "/e.data\n"
                   "quasistatic " + num(de) + " 68 1e-10 100000 upto\n");
  const auto th = test::read_thermo(dir + "/t.csv");
  const auto c = curve(th, u);
  for (size_t r = 1; r < c.size(); ++r) {
    if (th.at("broken")[r] > 0) break;
    EXPECT_NEAR(c[r].second / c[r].first, E, 1e-6 * E) << "row " << r;
  }
  // Poisson's ratio from the free particles' spread across the rows at 0.12% strain.
  const System s0 = read_data_file(u.data), s1 = read_data_file(dir + "/e.data");
  const auto spread = [](const System& s) {
    double lo = INFINITY, hi = -INFINITY;
    for (int64_t i = 0; i < s.n(); ++i)
      if (s.type[i] == 1) {
        lo = std::min(lo, s.x[1][i]);
        hi = std::max(hi, s.x[1][i]);
      }
    return hi - lo;
  };
  const double ex = 4 * de, ey = spread(s1) / spread(s0) - 1;
  EXPECT_NEAR(ey, std::sqrt((4 - (1 + ex) * (1 + ex)) / 3) - 1, 1e-9);
  EXPECT_NEAR(-ey / ex, 1.0 / 3, 0.002 / 3);  // finite strain: 1/3 (1 + 8e-4) at 0.12%
  // Strength: the peak stress, and the first break in the increment past 0.02.
  size_t first_break = 0;
  double peak = 0;
  for (size_t r = 0; r < c.size(); ++r) {
    peak = std::max(peak, c[r].second);
    if (!first_break && th.at("broken")[r] > 0) first_break = r;
  }
  ASSERT_GT(first_break, 0u);
  EXPECT_GT(c[first_break].first, ef);
  EXPECT_LE(c[first_break - 1].first, ef * (1 + 1e-12));
  EXPECT_LE(peak, E * ef * (1 + 1e-6));
  EXPECT_GE(peak, E * (ef - de));
  EXPECT_EQ(th.at("broken")[first_break], 10.0);  // one horizontal spring per row: cut through
  EXPECT_LT(c[first_break].second, 0.2 * peak);
}

TEST(Quasistatic, OnePolicyBreaksNoMoreThanAllAtOnce) {
  // At the failure increment every horizontal spring is past its limit; one at a time, the
  // first breaks unload the rest, so fewer break before the specimen is cut.
  const std::string dir = test::scratch_dir("qs_policy");
  const Uniaxial u = uniaxial_lattice(dir, 16, 6);
  std::map<std::string, double> broken;
  for (const std::string policy : {"one", "all"}) {
    test::run_script("read_data " + u.data + "\nbond 1 leb 1 1 1.02\n" + u.fixes + "thermo 1 " + dir + "/" + policy +
                     ".csv\nmin_modify break " + policy + "\nquasistatic 1e-3 30 1e-10 100000\n");
    broken[policy] = test::read_thermo(dir + "/" + policy + ".csv").at("broken").back();
  }
  EXPECT_GT(broken["one"], 0);
  EXPECT_LT(broken["one"], broken["all"]);
}

namespace {

// A 24 x 12 triangular lattice (spacing 1, K = 1, breaking at 5% stretch) between two grips of
// two columns, the right one moving 1 per unit of load; a thermo row every increment and dumps.
std::string qs_head(const std::string& dir, const std::string& out) {
  test::write_lattice(test::triangular_lattice(24, 12, 1, 2), dir + "/lat.data");
  return "read_data " + dir + "/lat.data\nbond 1 leb 1 1 1.05\nfix 2 0 0 0\nfix 3 1 0 0\nthermo 1 " + out +
         "/thermo.csv\ndump " + out + "/d.%d 10 id type x y sxx syy sxy\n";
}

std::string fracture_script(const std::string& dir, const std::string& out, const std::string& tail) {
  return qs_head(dir, out) + "quasistatic 0.02 " + tail + "\nwrite_data " + out + "/final.data\n";
}

}  // namespace

TEST(Quasistatic, SameBitsForAnyThreadCountAndStep) {
  const std::string dir = test::scratch_dir("qs_threads");
  std::vector<std::string> csv, data;
  const std::vector<std::pair<int, StepChoice>> runs = {
      {1, StepChoice::two_pass}, {2, StepChoice::two_pass}, {2, StepChoice::fused}};
  for (size_t k = 0; k < runs.size(); ++k) {
    const std::string out = dir + "/r" + std::to_string(k);
    test::scratch_dir("qs_threads/r" + std::to_string(k));
    test::run_script(fracture_script(dir, out, "46 1e-7 100000"), BackendChoice::cpu, runs[k].first, runs[k].second);
    csv.push_back(test::read_file(out + "/thermo.csv"));
    data.push_back(test::read_file(out + "/final.data"));
  }
  ASSERT_GT(test::read_thermo(dir + "/r0/thermo.csv").at("broken").back(), 0);  // it broke
  for (size_t k = 1; k < runs.size(); ++k) {
    // The provenance line names the thread count; the rows must agree to the bit.
    EXPECT_EQ(csv[k].substr(csv[k].find('\n')), csv[0].substr(csv[0].find('\n'))) << "run " << k;
    EXPECT_EQ(data[k], data[0]) << "run " << k;
  }
}

TEST(Quasistatic, ResumedFromACheckpointIsBitwiseTheUninterruptedRun) {
  const std::string dir = test::scratch_dir("qs_restart");
  const std::string whole = dir + "/whole", part = dir + "/part";
  test::scratch_dir("qs_restart/whole");
  test::scratch_dir("qs_restart/part");
  test::run_script(fracture_script(dir, whole, "60 1e-7 100000"));
  // Checkpoints every 15 increments; the second run starts from the one at increment 45.
  test::run_script(qs_head(dir, part) + "restart " + part + "/cp.%d 15\nquasistatic 0.02 45 1e-7 100000\n");
  test::run_script("read_restart " + part + "/cp.45\nthermo 1 " + part + "/thermo.csv\ndump " + part +
                   "/d.%d 10 id type x y sxx syy sxy\nquasistatic 0.02 60 1e-7 100000 upto\nwrite_data " + part +
                   "/final.data\n");
  const auto th = test::read_thermo(whole + "/thermo.csv");
  ASSERT_GT(th.at("broken")[45], 0);  // the checkpoint lies inside the fracture
  ASSERT_LT(th.at("broken")[45], th.at("broken").back());
  EXPECT_EQ(test::read_file(part + "/thermo.csv"), test::read_file(whole + "/thermo.csv"));
  EXPECT_EQ(test::read_file(part + "/final.data"), test::read_file(whole + "/final.data"));
  for (const int step : {50, 60})
    EXPECT_EQ(test::read_file(part + "/d." + std::to_string(step)), test::read_file(whole + "/d." + std::to_string(step)));
}

TEST(Quasistatic, HaltFailureStopsOnTheQuasiStaticCurve) {
  const std::string dir = test::scratch_dir("qs_halt");
  const Session s = test::run_script(qs_head(dir, dir) + "halt failure 0.2\nquasistatic 0.02 200 1e-7 100000\n");
  const auto th = test::read_thermo(dir + "/thermo.csv");
  EXPECT_LT(s.sys.step, 200);
  EXPECT_EQ(th.at("step").back(), static_cast<double>(s.sys.step));
}

TEST(Quasistatic, ARunAfterwardsStepsFromTheRelaxedState) {
  // The dynamic step reloads the springs broken quasi-statically (the fused step's slot flags
  // too) and starts at rest in equilibrium: with the grips held, nothing moves or breaks.
  const std::string dir = test::scratch_dir("qs_then_run");
  for (const StepChoice step : {StepChoice::two_pass, StepChoice::fused}) {
    const Session s = test::run_script(qs_head(dir, dir) + "quasistatic 0.02 48 1e-7 100000\nfix 3 0 0 0\nthermo 10 " +
                                           dir + "/run.csv\nrun 0.05 20\n",
                                       BackendChoice::cpu, 1, step);
    const auto th = test::read_thermo(dir + "/run.csv");
    const auto qs = test::read_thermo(dir + "/thermo.csv");
    ASSERT_GT(qs.at("broken").back(), 0);
    for (size_t r = 0; r < th.at("step").size(); ++r) {
      EXPECT_EQ(th.at("broken")[r], qs.at("broken").back());
      // At rest to the relaxation's accuracy: forces below FTOL = 1e-7 leave motions of ~1e-7 of
      // the spacing, energies of ~1e-14.
      EXPECT_NEAR(th.at("pe")[r], qs.at("pe").back(), 1e-12);
      EXPECT_LT(th.at("ke")[r], 1e-12);
    }
    EXPECT_EQ(s.sys.step, 68);
  }
}

TEST(Quasistatic, OneThermoCsvHoldsRowsOfOneKind) {
  const std::string dir = test::scratch_dir("qs_mixed_rows");
  int code = 0;
  const std::string msg = test::error_of(
      [&] {
        test::run_script(qs_head(dir, dir) + "run 0.05 50\nquasistatic 0.02 5 1e-7 1000\n");
      },
      &code);
  EXPECT_EQ(code, kExitInput);
  EXPECT_NE(msg.find("rows of one kind"), std::string::npos) << msg;
}

TEST(Quasistatic, BadArgumentsNameTheLine) {
  const std::string dir = test::scratch_dir("qs_args");
  const std::string head = qs_head(dir, dir);
  for (const auto& [line, what] : std::vector<std::pair<std::string, std::string>>{
           {"quasistatic 0.02 5 0 1000", "FTOL must be a positive number"},
           {"quasistatic 0.02 5 1e-7 0", "MAXITER must be >= 1"},
           {"quasistatic -1 5 1e-7 10", "DLOAD must be positive"},
           {"quasistatic 0.02 5 1e-7 10 -1", "ETOL must be a number >= 0"},
           {"min_modify break some", "min_modify break: one or all"},
           {"min_modify dtgrow 0.5", "dtgrow must be >= 1"},
           {"min_modify speed 2", "unknown keyword 'speed'"},
           {"min_modify dt", "usage: min_modify"},
       }) {
    int code = 0;
    const std::string msg = test::error_of([&] { test::run_script(head + line + "\n"); }, &code);
    EXPECT_EQ(code, kExitInput) << line;
    EXPECT_NE(msg.find("test.in:"), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << line << ": " << msg;
  }
}
