// `culsm --ensemble`: scenes packed onto one backend must write, file for file, the bytes they
// write when run alone (app/ensemble.hpp). The GPU variant runs on the GPU machine
// (bench/gpu_check.sh); the CPU one in CI.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>

#include "app/ensemble.hpp"
#include "backend/backend.hpp"
#include "io/errors.hpp"
#include "scenes.hpp"
#include "support.hpp"

using namespace culsm;
namespace fs = std::filesystem;

namespace {

// Scene k: its own lattice, spring and clamp speed; some with stress dumps, a checkpoint, a halt
// and a second run after it, one with another DT (a group of its own), one with a broken input.
struct SceneSpec {
  int nx, ny;
  std::string spring;
  double v;
  std::string extra;  // commands after the lattice set-up
  std::string runs;
};

std::vector<SceneSpec> scenes() {
  return {
      {41, 23, "leb 1 1 1.05", 0.05, "", "run 0.1 1500\n"},
      {30, 17, "leb 2 1 1.04", 0.02, "restart {out}/r.%d 500\n", "run 0.1 1500\n"},
      {52, 20, "leb 1 1 1.05", 0.025, "halt failure 0.3\n", "run 0.1 1500\nrun 0.1 200\n"},
      {25, 25, "cut 1 1 1.03", 0.04, "", "run 0.1 700\nrun 0.1 800\n"},
      {33, 19, "leb 1 1 1.05", 0.05, "", "run 0.05 1500\n"},
      {20, 10, "leb 1 1 1.05", 0.05, "mass 9 1\n", "run 0.1 100\n"},  // type 9 does not exist: exit 2
  };
}

std::string script_of(const SceneSpec& sp, const std::string& dir, const std::string& out) {
  std::string extra = sp.extra;
  const auto pos = extra.find("{out}");
  if (pos != std::string::npos) extra.replace(pos, 5, out);
  return test::pulled_lattice(dir, out, sp.nx, sp.ny, sp.spring, sp.v) + extra + sp.runs;
}

std::map<std::string, std::string> files_in(const std::string& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out[e.path().filename().string()] = test::read_file(e.path().string());
  return out;
}

// Every scene's outputs fall on multiples of 50 steps, so a packed group's batches (which end at
// the union of its scenes' output steps) are each scene's own: mixed precision, whose reference
// is re-taken at batch ends, gives the solo bits too.
void expect_ensemble_matches_solo(BackendChoice backend, const std::string& name,
                                  StepChoice step = StepChoice::automatic, Precision precision = Precision::float64) {
  const std::string root = test::scratch_dir(name);
  const auto specs = scenes();
  std::string list;
  for (size_t k = 0; k < specs.size(); ++k) {
    const std::string dir = root + "/scene" + std::to_string(k);
    for (const char* sub : {"/solo", "/packed"}) fs::create_directories(dir + sub);
    test::write_file(dir + "/packed.in", script_of(specs[k], dir, dir + "/packed"));
    list += dir + "/packed.in\n";
    const std::string solo = script_of(specs[k], dir, dir + "/solo");
    if (k + 1 < specs.size()) {
      test::run_script(solo, backend, 1, step, precision);
    } else {
      EXPECT_THROW(test::run_script(solo, backend, 1, step, precision), InputError);
    }
  }
  test::write_file(root + "/list", "# scenes\n" + list);
  Options opt;
  opt.backend = backend;
  opt.threads = 1;
  opt.quiet = true;
  opt.step = step;
  opt.precision = precision;
  EXPECT_EQ(run_ensemble(opt, root + "/list"), kExitInput);  // the broken scene, and only it
  for (size_t k = 0; k + 1 < specs.size(); ++k) {
    const std::string dir = root + "/scene" + std::to_string(k);
    const auto solo = files_in(dir + "/solo"), packed = files_in(dir + "/packed");
    EXPECT_GT(solo.size(), 3u) << dir;
    ASSERT_EQ(solo.size(), packed.size()) << dir;
    for (const auto& [file, bytes] : solo) {
      ASSERT_TRUE(packed.count(file)) << dir << "/" << file;
      const std::string& other = packed.at(file);
      const auto diff = std::mismatch(bytes.begin(), bytes.end(), other.begin(), other.end());
      EXPECT_TRUE(bytes == other) << "scene " << k << ": " << file << " differs from byte "
                                  << (diff.first - bytes.begin()) << " of " << bytes.size();
    }
  }
  // The halting scene did halt, and its second run went on from there.
  const auto thermo = test::read_thermo(root + "/scene2/solo/thermo.csv");
  EXPECT_LT(thermo.at("step").back(), 1700) << "the halt scene did not halt";
  EXPECT_GT(thermo.at("step").back(), 500) << "the halt scene halted at once";
}

}  // namespace

TEST(Ensemble, CpuOutputsAreThoseOfEachSceneAlone) {
  expect_ensemble_matches_solo(BackendChoice::cpu, "ensemble_cpu");
}

TEST(Ensemble, CpuFusedAndMixedOutputsAreThoseOfEachSceneAlone) {
  // The GPU's default step on a packed system (one parameter set per distinct K, R0, RC), in
  // float64 and in mixed precision.
  expect_ensemble_matches_solo(BackendChoice::cpu, "ensemble_cpu_fused", StepChoice::fused);
  expect_ensemble_matches_solo(BackendChoice::cpu, "ensemble_cpu_mixed", StepChoice::fused, Precision::mixed);
}

TEST(Ensemble, GpuOutputsAreThoseOfEachSceneAlone) {
  if (!(cuda_compiled() && cuda_device_count() > 0)) GTEST_SKIP() << "no CUDA device";
  expect_ensemble_matches_solo(BackendChoice::cuda, "ensemble_gpu");
}

TEST(Ensemble, ListErrorsNameTheFileAndLine) {
  const std::string dir = test::scratch_dir("ensemble_list");
  test::write_file(dir + "/list", "a.in b.in\n");
  Options opt;
  try {
    run_ensemble(opt, dir + "/list");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(dir + "/list:1:"), std::string::npos) << e.what();
  }
  test::write_file(dir + "/empty", "# nothing\n");
  EXPECT_THROW(run_ensemble(opt, dir + "/empty"), InputError);
}
