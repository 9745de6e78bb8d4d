// The breaking rule in whole runs: a spring breaks in the first step with r > RC and stays broken
// (leb, lecs), or re-engages when it comes back (cut).
#include <gtest/gtest.h>

#include <cmath>

#include "support.hpp"

using namespace culsm;

namespace {

// Two particles 10 apart; particle 2 is pulled away at speed v, so r(step) = 10 + v dt step.
std::string two_particles(const std::string& dir) {
  const std::string path = dir + "/pair.data";
  test::write_file(path,
                   "pair\n\n2 atoms\n1 bonds\n2 atom types\n1 bond types\n\n-1 20 xlo xhi\n-1 1 ylo yhi\n"
                   "-0.5 0.5 zlo zhi\n\nMasses\n\n1 1\n2 1\n\nAtoms # bond\n\n1 1 1 0 0 0\n2 1 2 10 0 0\n\n"
                   "Bonds\n\n1 1 1 2\n");
  return path;
}

}  // namespace

TEST(Breaking, LebBreaksAtTheFirstStepBeyondCutoffAndStaysBroken) {
  const std::string dir = test::scratch_dir("break_leb");
  const std::string data = two_particles(dir);
  // v dt = 0.003 per step: r > 10.1 first at step 34 (10.102); r = 10.099 at step 33.
  test::run_script("read_data " + data + "\nbond 1 leb 1e-3 10 10.1\nfix 1 0 0 0\nfix 2 0.003 0 0\n"
                   "thermo 1 " + dir + "/t.csv\nrun 1 40\nfix 2 -0.003 0 0\nrun 1 40\n");
  const auto th = test::read_thermo(dir + "/t.csv");
  for (size_t r = 0; r < th.at("step").size(); ++r) {
    const double step = th.at("step")[r];
    const double x2 = 10 + th.at("dx_2")[r];
    EXPECT_EQ(th.at("broken")[r], step >= 34 ? 1.0 : 0.0) << "step " << step << " r = " << x2;
    if (step >= 34) {
      EXPECT_EQ(th.at("pe")[r], 0.0);
      EXPECT_EQ(th.at("fx_1")[r], 0.0);
    }
  }
  EXPECT_LT(10 + th.at("dx_2").back(), 10.1);  // came back inside RC and still broken
}

TEST(Breaking, RedefiningTheSpringTypeAfterARunDoesNotHealIt) {
  // A new `bond` line for a type changes its parameters; a spring that broke stays broken.
  const std::string dir = test::scratch_dir("break_redefine");
  const std::string data = two_particles(dir);
  test::run_script("read_data " + data + "\nbond 1 leb 1e-3 10 10.1\nfix 1 0 0 0\nfix 2 0.003 0 0\n"
                   "thermo 1 " + dir + "/t.csv\nrun 1 40\nfix 2 -0.003 0 0\nbond 1 leb 2e-3 10 10.5\nrun 1 40\n");
  const auto th = test::read_thermo(dir + "/t.csv");
  EXPECT_EQ(th.at("broken").back(), 1.0);
  EXPECT_EQ(th.at("pe").back(), 0.0);
  EXPECT_LT(10 + th.at("dx_2").back(), 10.5);  // well inside the new RC, and still no force
}

TEST(Breaking, LecsUsesInitialLengthAndStrain) {
  const std::string dir = test::scratch_dir("break_lecs");
  const std::string data = two_particles(dir);
  // R0 = 10 (initial length), RC = 10 (1 + 0.01) = 10.1: same breaking step as leb above.
  test::run_script("read_data " + data + "\nbond 1 lecs 1e-3 0.01\nfix 1 0 0 0\nfix 2 0.003 0 0\n"
                   "thermo 1 " + dir + "/t.csv\nrun 1 40\n");
  const auto th = test::read_thermo(dir + "/t.csv");
  for (size_t r = 0; r < th.at("step").size(); ++r)
    EXPECT_EQ(th.at("broken")[r], th.at("step")[r] >= 34 ? 1.0 : 0.0) << "step " << th.at("step")[r];
  EXPECT_NEAR(th.at("fx_1")[33], 1e-3 * 0.099, 1e-12);  // K (r - R0) just before breaking
}

TEST(Breaking, CutDisengagesAndReengages) {
  const std::string dir = test::scratch_dir("break_cut");
  const std::string data = two_particles(dir);
  test::run_script("read_data " + data + "\nbond 1 cut 1e-3 10 10.1\nfix 1 0 0 0\nfix 2 0.003 0 0\n"
                   "thermo 1 " + dir + "/t.csv\nrun 1 40\nfix 2 -0.003 0 0\nrun 1 40\n");
  const auto th = test::read_thermo(dir + "/t.csv");
  for (size_t r = 0; r < th.at("step").size(); ++r) {
    const double rr = 10 + th.at("dx_2")[r];
    const bool beyond = rr > 10.1 + 1e-12;
    const bool inside = rr < 10.1 - 1e-12;
    if (beyond) {
      EXPECT_EQ(th.at("broken")[r], 1.0) << "r = " << rr;
    }
    if (inside) {
      EXPECT_EQ(th.at("broken")[r], 0.0) << "r = " << rr;
      // harmonic/shift/cut energy K/2 [(r - R0)^2 - (RC - R0)^2]
      EXPECT_NEAR(th.at("pe")[r], 0.5e-3 * ((rr - 10) * (rr - 10) - 0.01), 1e-15);
    }
  }
  EXPECT_EQ(th.at("broken").back(), 0.0);
}
