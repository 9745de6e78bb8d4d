// --precision mixed (kernel_data.hpp: float32 displacements over float32 references re-taken
// every batch, float32 velocities, float64 arithmetic) against the float64 step.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>

#include "io/errors.hpp"
#include "scenes.hpp"
#include "support.hpp"

using namespace culsm;
namespace fs = std::filesystem;

namespace {

// A 61 x 41 triangular lattice pulled at 0.05 a per unit time with RC = 2 a, far beyond reach:
// 3000 elastic steps to 25% strain, thermo every `every` steps (the batch length, up to the
// 1000 steps of one mixed reference), a dump at the end.
std::string elastic_pull(const std::string& dir, const std::string& out, int every) {
  fs::create_directories(out);
  test::write_lattice(test::triangular_lattice(61, 41, 1, 2), dir + "/lat.data");
  std::ostringstream s;
  s << "read_data " << dir << "/lat.data\nbond 1 leb 1 1 2\nfix 2 0 0 0\nfix 3 0.05 0 0\n"
    << "thermo " << every << " " << out << "/thermo.csv\ndump " << out << "/d.%d 3000 id type x y vx vy\n"
    << "run 0.1 3000\n";
  return s.str();
}

Session run(const std::string& text, Precision precision, int threads = 1) {
  return test::run_script(text, BackendChoice::cpu, threads, StepChoice::fused, precision);
}

double relative(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); }

std::string thermo_rows(const std::string& path) {
  const std::string text = test::read_file(path);
  return text.substr(text.find('\n') + 1);
}

}  // namespace

TEST(Mixed, ElasticEnergiesWithinOneMillionthOfFloat64) {
  // The bound is the (pre-fracture energies within 1e-6 of float64). Storage rounding is
  // 2^-24 of one batch's displacement per step and the springs pull free particles back, so the
  // error stays far below it; prescribed motion is replayed in float64, so the clamp's
  // displacement, and with it the loading, is exact.
  const std::string dir = test::scratch_dir("mixed_energy");
  for (const int every : {100, 1000}) {
    const std::string f64 = dir + "/f64_" + std::to_string(every), mx = dir + "/mx_" + std::to_string(every);
    run(elastic_pull(dir, f64, every), Precision::float64);
    const Session s = run(elastic_pull(dir, mx, every), Precision::mixed);
    EXPECT_NE(s.provenance.find("precision mixed"), std::string::npos) << s.provenance;
    const auto a = test::read_thermo(f64 + "/thermo.csv"), b = test::read_thermo(mx + "/thermo.csv");
    ASSERT_EQ(a.at("pe").size(), b.at("pe").size());
    double pe = 0, ke = 0;
    for (size_t k = 1; k < a.at("pe").size(); ++k) {
      pe = std::max(pe, relative(b.at("pe")[k], a.at("pe")[k]));
      ke = std::max(ke, relative(b.at("ke")[k], a.at("ke")[k]));
      EXPECT_EQ(b.at("dx_3")[k], a.at("dx_3")[k]) << "clamp displacement at row " << k;
    }
    std::printf("mixed vs float64, batches of %d: max relative pe %.2e, ke %.2e\n", every, pe, ke);
    EXPECT_LT(pe, 1e-6);
    EXPECT_LT(ke, 1e-6);
    EXPECT_GT(a.at("pe").back(), 1.0) << "the scene must be loaded";
    EXPECT_EQ(a.at("broken").back(), 0.0);
  }
}

TEST(Mixed, ThreeDimensionalEnergiesWithinOneMillionthOfFloat64) {
  // A 10 x 6 x 5 simple cubic block with face diagonals (18 slots: the generic-width loop), stress
  // free at rest, one face held and the opposite one pulled. (With the diagonals' R0 = 1 the block
  // collapses violently and is chaotic: a 1e-9 nudge of one particle changes pe by 1e-2.)
  const std::string dir = test::scratch_dir("mixed_3d");
  test::write_cubic_block(dir + "/cube.data", 10, 6, 5);
  std::string bonds;
  for (const char* pair : {"1 1", "1 2", "1 3", "2 2", "3 3"})
    bonds += std::string("create_bonds ") + pair + " 1 0.9 1.1\ncreate_bonds " + pair + " 2 1.3 1.5\n";
  for (const char* prec : {"f64", "mx"}) {
    const std::string out = dir + "/" + prec;
    fs::create_directories(out);
    run("read_data " + dir + "/cube.data\n" + bonds + "bond 1 leb 1 1 3\nbond 2 leb 0.5 1.4142135623730951 4\nfix 2 0 0 0\nfix 3 0.02 0 0\nthermo 100 " +
            out + "/thermo.csv\nrun 0.1 2000\n",
        std::string(prec) == "mx" ? Precision::mixed : Precision::float64);
  }
  const auto a = test::read_thermo(dir + "/f64/thermo.csv"), b = test::read_thermo(dir + "/mx/thermo.csv");
  double pe = 0;
  for (size_t k = 1; k < a.at("pe").size(); ++k) pe = std::max(pe, relative(b.at("pe")[k], a.at("pe")[k]));
  std::printf("3D mixed vs float64: max relative pe %.2e\n", pe);
  EXPECT_LT(pe, 1e-6);
  EXPECT_GT(a.at("pe").back(), 0.1);
  EXPECT_EQ(a.at("broken").back(), 0.0);
}

TEST(Mixed, SameBitsForAnyThreadCountAndSplitRuns) {
  // Re-reference points are the batch ends, which depend only on the script's output steps.
  const std::string dir = test::scratch_dir("mixed_bits");
  const std::string one = dir + "/one", two = dir + "/two", split = dir + "/split";
  run(elastic_pull(dir, one, 500), Precision::mixed, 1);
  run(elastic_pull(dir, two, 500), Precision::mixed, 2);
  std::string text = elastic_pull(dir, split, 500);
  text.replace(text.find("run 0.1 3000"), 12, "run 0.1 1500\nrun 0.1 1500");
  run(text, Precision::mixed, 2);
  EXPECT_EQ(test::read_file(two + "/d.3000"), test::read_file(one + "/d.3000"));
  EXPECT_EQ(test::read_file(split + "/d.3000"), test::read_file(one + "/d.3000"));
  EXPECT_EQ(thermo_rows(split + "/thermo.csv"), thermo_rows(one + "/thermo.csv"));
}

TEST(Mixed, RefusedWhereTheFusedStepCannotRun) {
  // lecs springs take R0 from each spring's initial length, which differ on a perturbed lattice:
  // no per-type table, no fused step.
  const std::string dir = test::scratch_dir("mixed_lecs");
  test::Lattice lat = test::triangular_lattice(11, 7, 1, 2);
  for (size_t i = 0; i < lat.x.size(); ++i) lat.x[i] += 0.01 * std::sin(double(i));
  test::write_lattice(lat, dir + "/lat.data");
  try {
    run("read_data " + dir + "/lat.data\nbond 1 lecs 1 0.05\nfix 2 0 0 0\nrun 0.1 10\n", Precision::mixed);
    FAIL() << "mixed precision ran a scene the fused step cannot";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), kExitUsage);
    EXPECT_NE(std::string(e.what()).find("--precision mixed"), std::string::npos) << e.what();
  }
}
