// The spring law against its own energy (force = -dE/dr by central differences, as JAX-MD would
// take the gradient) and the cutoff-code state machine.
#include <gtest/gtest.h>

#include <cmath>

#include "physics/spring_law.hpp"
#include "physics/virial.hpp"

using namespace culsm;

namespace {

// Radial force from the factor: F_i = f d with d = x_j - x_i, so the force along +r on j is -f r.
double radial_force(double k, double r0, double code, double r) { return -spring_force_factor(k, r0, code, r * r) * r; }

double energy(double k, double r0, double code, double r) { return spring_energy(k, r0, code, r * r); }

}  // namespace

TEST(SpringLaw, ForceIsMinusEnergyGradient) {
  const double k = 1e-3, r0 = 10, rc = 10.1;
  for (const SpringStyle style : {SpringStyle::leb, SpringStyle::cut}) {
    const double code = encode_cutoff(style, rc);
    for (const double r : {9.5, 9.99, 10.0, 10.03, 10.0999}) {
      const double h = 1e-6;
      const double fd = -(energy(k, r0, code, r + h) - energy(k, r0, code, r - h)) / (2 * h);
      // Central differences of a quadratic are exact up to round-off: |dE| ~ 1e-9 * 1e-16 / 1e-6.
      EXPECT_NEAR(radial_force(k, r0, code, r), fd, 1e-12) << "r = " << r;
    }
  }
}

TEST(SpringLaw, EnergiesFollowTheDocumentedConventions) {
  const double k = 2, r0 = 1, rc = 1.5;
  EXPECT_DOUBLE_EQ(energy(k, r0, encode_cutoff(SpringStyle::leb, rc), 1.2), 0.5 * 2 * 0.04);
  // cut: shifted by -Umin = -K (RC - R0)^2 / 2, so it is continuous (zero) at RC.
  EXPECT_DOUBLE_EQ(energy(k, r0, encode_cutoff(SpringStyle::cut, rc), 1.2), 0.5 * 2 * (0.04 - 0.25));
  EXPECT_NEAR(energy(k, r0, encode_cutoff(SpringStyle::cut, rc), rc), 0, 1e-15);
}

TEST(SpringLaw, IrreversibleSpringBreaksOnceBeyondCutoff) {
  const double rc = 10.1;
  double code = encode_cutoff(SpringStyle::leb, rc);
  EXPECT_TRUE(engaged(code, rc * rc));  // r == RC still holds
  code = next_cutoff_code(code, rc * rc);
  EXPECT_FALSE(is_broken_for_good(code));
  const double beyond = std::nextafter(rc * rc, 1e9);
  EXPECT_FALSE(engaged(code, beyond));
  code = next_cutoff_code(code, beyond);
  EXPECT_TRUE(is_broken_for_good(code));
  // Back inside: stays broken, carries no force.
  EXPECT_FALSE(engaged(code, 100.0));
  EXPECT_EQ(spring_force_factor(1, 10, code, 100.0), 0.0);
  EXPECT_EQ(next_cutoff_code(code, 100.0), code);
}

TEST(SpringLaw, ReversibleSpringReengages) {
  const double rc = 11;
  const double code = encode_cutoff(SpringStyle::cut, rc);
  EXPECT_FALSE(engaged(code, 130.0));
  EXPECT_EQ(next_cutoff_code(code, 130.0), code);  // state never changes
  EXPECT_TRUE(engaged(code, 110.0));
  EXPECT_GT(spring_force_factor(1, 10, code, 110.0), 0.0);
}

TEST(SpringLaw, CoincidentDisengagedParticlesGiveZeroNotNaN) {
  EXPECT_EQ(spring_force_factor(1, 10, 0.0, 0.0), 0.0);
}

TEST(Virial, VoigtOrderMatchesLammps) {
  const int a[6] = {0, 1, 2, 0, 0, 1}, b[6] = {0, 1, 2, 1, 2, 2};
  for (int q = 0; q < 6; ++q) {
    EXPECT_EQ(voigt_a(q), a[q]);
    EXPECT_EQ(voigt_b(q), b[q]);
  }
}
