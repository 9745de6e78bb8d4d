// Homogeneous triangular lattices: the elastic constants of a nearest-neighbour spring network and
// the conservation laws of the integrator.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "io/data_file.hpp"
#include "support.hpp"

using namespace culsm;

TEST(TriangularLattice, YoungsModulusAndPoissonRatioMatchTheory) {
  // A nearest-neighbour triangular network of springs K has, in 2D, E = 2 K / sqrt(3) (force per
  // length) and nu = 1/3, independent of the spacing. We stretch it affinely in x by eps, hold the
  // clamp columns in x only (free in y, so the stress is uniaxial), relax the rest with damping,
  // then read the stress from the clamp reaction and the lateral strain from the positions.
  const std::string dir = test::scratch_dir("modulus");
  const int nx = 40, ny = 24;
  const double a = 1, k = 1, eps = 1e-4;
  auto lat = test::triangular_lattice(nx, ny, a, 2);
  for (double& x : lat.x) x *= 1 + eps;
  test::write_lattice(lat, dir + "/lat.data");
  // Critical damping of the lowest modes (wavelength ~ 2 L): gamma ~ 2 pi c / L with c ~ a
  // sqrt(K/m); 60000 steps of dt = 0.2 relax the residual to well below the 1% tolerance.
  test::run_script("read_data " + dir + "/lat.data\nbond 1 leb 1 1 2\nfix 2 0 NULL 0\nfix 3 0 NULL 0\n"
                   "damp 0.1\nthermo 1000 " + dir + "/thermo.csv\nrun 0.2 60000\nwrite_data " + dir + "/final.data\n");
  const auto th = test::read_thermo(dir + "/thermo.csv");
  const double fx = th.at("fx_3").back();
  // Stress: the right clamp's reaction over the specimen height, ny rows of height a sqrt(3)/2.
  const double height = ny * a * std::sqrt(3.0) / 2;
  const double sigma = -fx / height;  // springs pull the right clamp inwards (negative x)
  const double E = sigma / eps;
  EXPECT_NEAR(E, 2 * k / std::sqrt(3.0), 0.01 * 2 * k / std::sqrt(3.0));

  // Lateral strain from the mean y of the top and bottom rows in the middle third.
  const System fin = read_data_file(dir + "/final.data");
  double top = 0, bottom = 0;
  int ntop = 0, nbottom = 0;
  for (int64_t p = 0; p < fin.n(); ++p) {
    const int64_t idx = fin.id[p] - 1;
    const int i = static_cast<int>(idx % nx), j = static_cast<int>(idx / nx);
    if (i < nx / 3 || i >= 2 * nx / 3) continue;
    if (j == ny - 1) { top += fin.x[1][p]; ++ntop; }
    if (j == 0) { bottom += fin.x[1][p]; ++nbottom; }
  }
  const double h0 = (ny - 1) * a * std::sqrt(3.0) / 2;
  const double eps_y = (top / ntop - bottom / nbottom - h0) / h0;
  const double nu = -eps_y / eps;
  EXPECT_NEAR(nu, 1.0 / 3.0, 0.02 / 3.0);
}

TEST(TriangularLattice, NveConservesEnergyAndMomentum) {
  // A free lattice with random velocities (zero net momentum). Velocity Verlet's energy error is
  // bounded and oscillates at O((omega dt)^2) relative, with no drift; dt = 0.05 / omega_max
  // keeps it below 1e-3 of the kinetic energy. Momentum is conserved to round-off because every
  // spring force enters both ends with opposite sign.
  const std::string dir = test::scratch_dir("nve");
  auto lat = test::triangular_lattice(20, 20, 1, 0);
  test::write_lattice(lat, dir + "/lat.data");
  // Add velocities: rewrite the data file with a Velocities section.
  std::mt19937_64 rng(12345);
  std::normal_distribution<double> gauss(0, 1e-3);
  std::vector<double> vx(lat.x.size()), vy(lat.x.size());
  double mx = 0, my = 0;
  for (size_t i = 0; i < vx.size(); ++i) {
    vx[i] = gauss(rng);
    vy[i] = gauss(rng);
    mx += vx[i];
    my += vy[i];
  }
  std::string vel = "\nVelocities\n\n";
  for (size_t i = 0; i < vx.size(); ++i) {
    vx[i] -= mx / vx.size();
    vy[i] -= my / vy.size();
    char row[128];
    std::snprintf(row, sizeof row, "%zu %.17g %.17g 0\n", i + 1, vx[i], vy[i]);
    vel += row;
  }
  test::write_file(dir + "/lat.data", test::read_file(dir + "/lat.data") + vel);
  // omega_max <= sqrt(12 K/m) for 6 neighbours; dt = 0.05 / sqrt(12).
  const double dt = 0.05 / std::sqrt(12.0);
  test::run_script("read_data " + dir + "/lat.data\nbond 1 leb 1 1 2\nthermo 100 " + dir + "/thermo.csv\n"
                   "dump " + dir + "/end.%d.dump 20000 id vx vy\nrun " + std::to_string(dt) + " 20000\n");
  const auto th = test::read_thermo(dir + "/thermo.csv");
  const auto& et = th.at("etotal");
  const double e0 = et.front(), ke0 = th.at("ke").front();
  double worst = 0;
  for (const double e : et) worst = std::max(worst, std::abs(e - e0));
  EXPECT_LT(worst, 1e-3 * ke0);
  EXPECT_GT(worst, 0.0);  // a real dynamics, not a frozen lattice
  // Drift: the mean of the last tenth against the first tenth, far below the oscillation bound.
  const size_t tenth = et.size() / 10;
  double first = 0, last = 0;
  for (size_t i = 0; i < tenth; ++i) {
    first += et[i];
    last += et[et.size() - 1 - i];
  }
  EXPECT_LT(std::abs(last - first) / tenth, 2e-4 * ke0);

  const std::string end = test::read_file(dir + "/end.20000.dump");
  std::istringstream in(end.substr(end.find("vy\n") + 3));
  double px = 0, py = 0, id, a, b;
  while (in >> id >> a >> b) {
    px += a;
    py += b;
  }
  // Each step adds and removes equal and opposite forces: momentum stays at round-off of
  // sum |v| ~ 400 * 1e-3 * 1e-16 per step; 1e-13 is a generous bound over 20000 steps.
  EXPECT_LT(std::abs(px), 1e-13);
  EXPECT_LT(std::abs(py), 1e-13);
}
