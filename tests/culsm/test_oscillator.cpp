// The two-particle harmonic oscillator of the paper's Fig. 3: m = 1, k = 1e-4, r0 = 10, one
// particle fixed at 0, the other released from rest at 15, dt = 1, 1000 time units, output every
// 10.
#include <gtest/gtest.h>

#include <cmath>

#include "support.hpp"

using namespace culsm;

namespace {

struct Oscillator {
  std::vector<double> t, x, v;
};

Oscillator run_oscillator(const std::string& dir) {
  test::write_file(dir + "/osc.data",
                   "oscillator\n\n2 atoms\n1 bonds\n2 atom types\n1 bond types\n\n-1 20 xlo xhi\n-1 1 ylo yhi\n"
                   "-0.5 0.5 zlo zhi\n\nMasses\n\n1 1\n2 1\n\nAtoms # bond\n\n1 1 1 0 0 0\n2 1 2 15 0 0\n\n"
                   "Bonds\n\n1 1 1 2\n");
  test::run_script("read_data " + dir + "/osc.data\nbond 1 leb 1e-4 10 1e6\nfix 1 0 0 0\n"
                   "dump " + dir + "/osc.%d.dump 10 id x vx\nrun 1 1000\n");
  Oscillator o;
  for (int step = 0; step <= 1000; step += 10) {
    const std::string text = test::read_file(dir + "/osc." + std::to_string(step) + ".dump");
    const auto last = text.rfind("\n2 ");
    double x = 0, v = 0;
    EXPECT_EQ(std::sscanf(text.c_str() + last + 3, "%lf %lf", &x, &v), 2);
    o.t.push_back(step);
    o.x.push_back(x);
    o.v.push_back(v);
  }
  return o;
}

}  // namespace

TEST(Oscillator, MatchesAnalyticSolutionWithinVerletPhaseError) {
  const auto o = run_oscillator(test::scratch_dir("osc_analytic"));
  const double m = 1, k = 1e-4, dt = 1, amplitude = 5;
  const double w = std::sqrt(k / m);
  // Velocity Verlet reproduces x_n = r0 + A cos(w~ t_n) exactly, with cos(w~ dt) = 1 - (w dt)^2/2
  // (starting from rest, the amplitude is exact). So |x_n - x(t_n)| <= A |w~ - w| t_n; w~ - w is
  // about w^3 dt^2 / 24 (4.2e-7 here), giving at most 2.1e-4 at t = 1000.
  const double w_discrete = std::acos(1 - 0.5 * (w * dt) * (w * dt)) / dt;
  for (size_t n = 0; n < o.t.size(); ++n) {
    const double exact = 10 + amplitude * std::cos(w * o.t[n]);
    const double bound = amplitude * std::abs(w_discrete - w) * o.t[n] + 1e-12;
    EXPECT_LE(std::abs(o.x[n] - exact), bound) << "t = " << o.t[n];
  }
  EXPECT_GT(std::abs(o.x.back() - (10 + amplitude * std::cos(w * 1000))), 1e-6);  // the bound is not vacuous
}

TEST(Oscillator, MatchesTheDiscreteVerletRecurrenceToRoundOff) {
  const auto o = run_oscillator(test::scratch_dir("osc_recurrence"));
  // The same half-step scheme written out by hand.
  const double k = 1e-4, r0 = 10, dt = 1, h = 0.5 * dt / 1.0;
  double x = 15, v = 0;
  auto force = [&](double xx) { return -k * (xx - r0); };
  double f = force(x);
  size_t out = 1;
  for (int step = 1; step <= 1000; ++step) {
    v += h * f;
    x += dt * v;
    f = force(x);
    v += h * f;
    if (step % 10 == 0) {
      // Round-off only: both are the same float64 operations up to fused multiply-adds.
      EXPECT_NEAR(o.x[out], x, 1e-12 * 15) << "step " << step;
      EXPECT_NEAR(o.v[out], v, 1e-12 * 0.05) << "step " << step;
      ++out;
    }
  }
  // Closed form of the recurrence, as an independent check of the hand loop.
  const double w_discrete = std::acos(1 - 0.5 * k * dt * dt);
  EXPECT_NEAR(o.x.back(), r0 + 5 * std::cos(w_discrete * 1000), 1e-10);
}
