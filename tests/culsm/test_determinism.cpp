// Results do not depend on the thread count or on how a run is split by checkpoints: forces are
// gathered per particle in a fixed order and reductions use a fixed tree, with no atomics.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "scenes.hpp"
#include "support.hpp"

using namespace culsm;
namespace fs = std::filesystem;

namespace {

// Thermo without its provenance line (which names the thread count).
std::string thermo_rows(const std::string& path) {
  const std::string text = test::read_file(path);
  return text.substr(text.find('\n') + 1);
}

// Springs break from about step 300 on (RC = 1.05 a, pulled at 0.05 a per unit time), so the
// comparison covers the break decisions as well as the elastic phase.
const char* kSpring = "leb 1 1 1.05";

}  // namespace

TEST(Determinism, ThreadCountDoesNotChangeAnyByte) {
  const std::string dir = test::scratch_dir("det_threads");
  std::string first_thermo;
  std::vector<std::string> first_dumps;
  for (const int threads : {1, 2, 3}) {
    const std::string out = dir + "/t" + std::to_string(threads);
    fs::create_directories(out);
    test::run_script(test::pulled_lattice(dir, out, 41, 23, kSpring, 0.05) + "run 0.1 2000\n", BackendChoice::cpu,
                     threads);
    std::vector<std::string> dumps;
    for (int step = 0; step <= 2000; step += 250) dumps.push_back(test::read_file(out + "/d." + std::to_string(step)));
    if (threads == 1) {
      first_thermo = thermo_rows(out + "/thermo.csv");
      first_dumps = dumps;
      // The scene must actually break, or the test would not cover the breaking rule.
      const auto th = test::read_thermo(out + "/thermo.csv");
      ASSERT_GT(th.at("broken").back(), 10.0);
      continue;
    }
    EXPECT_EQ(thermo_rows(out + "/thermo.csv"), first_thermo) << threads << " threads";
    for (size_t k = 0; k < dumps.size(); ++k) EXPECT_EQ(dumps[k], first_dumps[k]) << threads << " threads, dump " << k;
  }
}

TEST(Determinism, ResumedRunIsBitwiseIdentical) {
  const std::string dir = test::scratch_dir("det_restart");
  const std::string full = dir + "/full", resumed = dir + "/resumed";
  fs::create_directories(full);
  fs::create_directories(resumed);
  test::run_script(test::pulled_lattice(dir, full, 41, 23, kSpring, 0.05) + "restart " + full +
                   "/ck.%d 500\nrun 0.1 2000\n");
  // Resume from the checkpoint at step 1000, after the first breaks, and run to the same end.
  ASSERT_TRUE(fs::exists(full + "/ck.1000"));
  test::run_script("read_restart " + full + "/ck.1000\nthermo 50 " + resumed + "/thermo.csv\ndump " + resumed +
                   "/d.%d 250 id type x y vx vy sxx syy sxy\nrun 0.1 2000 upto\n");
  for (int step = 1000; step <= 2000; step += 250) {
    const std::string name = "/d." + std::to_string(step);
    EXPECT_EQ(test::read_file(resumed + name), test::read_file(full + name)) << "dump at step " << step;
  }
  // The checkpoint carries the thermo rows before it, so the resumed CSV is the uninterrupted
  // run's, provenance line included (same build, backend and thread count).
  EXPECT_EQ(test::read_file(resumed + "/thermo.csv"), test::read_file(full + "/thermo.csv"));
}

TEST(Determinism, SplitRunsEqualOneRun) {
  // `run 0.1 700` + `run 0.1 1300` is the same trajectory as `run 0.1 2000` (time bookkeeping,
  // forces carried over, no re-evaluation that could change a break decision).
  const std::string dir = test::scratch_dir("det_split");
  const std::string one = dir + "/one", two = dir + "/two";
  fs::create_directories(one);
  fs::create_directories(two);
  test::run_script(test::pulled_lattice(dir, one, 41, 23, kSpring, 0.05) + "run 0.1 2000\n");
  test::run_script(test::pulled_lattice(dir, two, 41, 23, kSpring, 0.05) + "run 0.1 700\nrun 0.1 1300\n");
  EXPECT_EQ(test::read_file(two + "/d.2000"), test::read_file(one + "/d.2000"));
}

TEST(Determinism, FusedStepGivesTheTwoPassStepsBits) {
  // The GPU's fused step (each spring evaluated at both ends, SlotModel) run on the CPU against
  // the two-pass step, through fracture: same dumps and thermo rows to the last bit.
  const std::string dir = test::scratch_dir("det_fused");
  const std::string two = dir + "/two", fused = dir + "/fused";
  fs::create_directories(two);
  fs::create_directories(fused);
  test::run_script(test::pulled_lattice(dir, two, 41, 23, kSpring, 0.05) + "run 0.1 700\nrun 0.1 1300\n",
                   BackendChoice::cpu, 2);
  const Session s = test::run_script(test::pulled_lattice(dir, fused, 41, 23, kSpring, 0.05) +
                                     "run 0.1 700\nrun 0.1 1300\n", BackendChoice::cpu, 2, StepChoice::fused);
  ASSERT_NE(s.provenance.find("fused"), std::string::npos) << s.provenance;
  for (int step = 0; step <= 2000; step += 250) {
    const std::string name = "/d." + std::to_string(step);
    EXPECT_EQ(test::read_file(fused + name), test::read_file(two + name)) << "dump at step " << step;
  }
  EXPECT_EQ(thermo_rows(fused + "/thermo.csv"), thermo_rows(two + "/thermo.csv"));
  EXPECT_GT(test::read_thermo(two + "/thermo.csv").at("broken").back(), 10.0);
}

TEST(Determinism, PersistentStepsRunAsTheFusedStepOnTheCpu) {
  // --step persistent, resident and cluster are CUDA launch schemes; the CPU backend runs their
  // arithmetic, the fused step, and says so in the provenance line rather than naming a kernel it
  // does not have.
  const std::string dir = test::scratch_dir("det_persistent");
  const std::string fused = dir + "/fused";
  fs::create_directories(fused);
  test::run_script(test::pulled_lattice(dir, fused, 41, 23, kSpring, 0.05) + "run 0.1 1000\n", BackendChoice::cpu, 2,
                   StepChoice::fused);
  for (const StepChoice step : {StepChoice::persistent, StepChoice::resident, StepChoice::cluster}) {
    const std::string pers = dir + (step == StepChoice::resident  ? "/resident"
                                    : step == StepChoice::cluster ? "/cluster"
                                                                  : "/persistent");
    fs::create_directories(pers);
    const Session s = test::run_script(test::pulled_lattice(dir, pers, 41, 23, kSpring, 0.05) + "run 0.1 1000\n",
                                       BackendChoice::cpu, 2, step);
    EXPECT_NE(s.provenance.find("fused"), std::string::npos) << s.provenance;
    EXPECT_EQ(s.provenance.find("persistent"), std::string::npos) << s.provenance;
    for (int k = 0; k <= 1000; k += 250) {
      const std::string name = "/d." + std::to_string(k);
      EXPECT_EQ(test::read_file(pers + name), test::read_file(fused + name)) << pers << ": dump at step " << k;
    }
    EXPECT_EQ(thermo_rows(pers + "/thermo.csv"), thermo_rows(fused + "/thermo.csv")) << pers;
  }
}
