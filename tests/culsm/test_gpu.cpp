// The CUDA backend against the CPU backend. Skipped where no GPU is present (CI); run on the GPU
// machine by bench/gpu_check.sh, which records the output in bench/RESULTS.md.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <regex>
#include <sstream>

#ifdef CULSM_TEST_CUDA_RUNTIME
#include <cuda_runtime.h>
#endif

#include "backend/backend.hpp"
#include "io/errors.hpp"
#include "scenes.hpp"
#include "support.hpp"

using namespace culsm;
namespace fs = std::filesystem;

namespace {

bool have_gpu() { return cuda_compiled() && cuda_device_count() > 0; }

// The numeric columns of a dump's atom rows.
std::vector<std::vector<double>> atom_rows(const std::string& path) {
  std::istringstream in(test::read_file(path));
  std::string line;
  while (std::getline(in, line) && line.rfind("ITEM: ATOMS", 0) != 0) {
  }
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::vector<double> row;
    for (double v; ls >> v;) row.push_back(v);
    rows.push_back(row);
  }
  return rows;
}

// The resident step capped at 4, 2 and 1 threads per particle (--lanes), outputs into
// dir/resident4, dir/resident2 and dir/resident1; `script` makes a run's script from its folder.
template <typename Script>
void run_resident_lanes(const Script& script, const std::string& dir) {
  for (const int lanes : {4, 2, 1})
    test::run_script(script(dir + "/resident" + std::to_string(lanes)), BackendChoice::cuda, 1, StepChoice::resident,
                     Precision::float64, lanes);
}

}  // namespace

TEST(Gpu, MatchesCpuBeforeAnyBreak) {
  if (!have_gpu()) GTEST_SKIP() << "no CUDA device";
  // RC far beyond reach: 1000 elastic steps with random-looking wave fronts from the clamps.
  const std::string dir = test::scratch_dir("gpu_vs_cpu");
  for (const char* b : {"cpu", "gpu"}) fs::create_directories(dir + "/" + b);
  const std::string cpu = dir + "/cpu", gpu = dir + "/gpu";
  test::run_script(test::pulled_lattice(dir, cpu, 61, 41, "leb 1 1 2", 0.05) + "run 0.1 1000\n", BackendChoice::cpu);
  test::run_script(test::pulled_lattice(dir, gpu, 61, 41, "leb 1 1 2", 0.05) + "run 0.1 1000\n", BackendChoice::cuda);
  const auto c = atom_rows(cpu + "/d.1000"), g = atom_rows(gpu + "/d.1000");
  ASSERT_EQ(c.size(), g.size());
  // Positions relative to the specimen size (columns: id type x y vx vy sxx syy sxy). The two
  // backends differ only in fused multiply-adds and reduction trees: round-off, ~1e-15.
  double scale = 0, worst = 0;
  for (const auto& row : c) scale = std::max({scale, std::abs(row[2]), std::abs(row[3])});
  for (size_t k = 0; k < c.size(); ++k)
    for (int col : {2, 3}) worst = std::max(worst, std::abs(c[k][col] - g[k][col]));
  std::printf("gpu vs cpu: max |dx| / max |x| = %.3e\n", worst / scale);
  EXPECT_LT(worst / scale, 1e-12);
  const auto tc = test::read_thermo(cpu + "/thermo.csv"), tg = test::read_thermo(gpu + "/thermo.csv");
  for (size_t r = 0; r < tc.at("pe").size(); ++r) {
    EXPECT_NEAR(tg.at("pe")[r], tc.at("pe")[r], 1e-12 * std::abs(tc.at("pe")[r]) + 1e-300) << "row " << r;
    EXPECT_EQ(tg.at("broken")[r], 0.0);
  }
}

TEST(Gpu, RepeatedRunsAreBitwiseIdentical) {
  if (!have_gpu()) GTEST_SKIP() << "no CUDA device";
  // With breaking: the break decisions and the fixed-tree reductions must repeat exactly.
  const std::string dir = test::scratch_dir("gpu_repeat");
  for (const char* b : {"a", "b"}) fs::create_directories(dir + "/" + b);
  for (const char* b : {"a", "b"})
    test::run_script(test::pulled_lattice(dir, dir + "/" + b, 41, 23, "leb 1 1 1.05", 0.05) + "run 0.1 2000\n",
                     BackendChoice::cuda);
  for (int step = 0; step <= 2000; step += 250) {
    const std::string name = "/d." + std::to_string(step);
    EXPECT_EQ(test::read_file(dir + "/a" + name), test::read_file(dir + "/b" + name)) << "step " << step;
  }
  EXPECT_EQ(test::read_file(dir + "/a/thermo.csv"), test::read_file(dir + "/b/thermo.csv"));
  EXPECT_GT(test::read_thermo(dir + "/a/thermo.csv").at("broken").back(), 10.0);
}

TEST(Gpu, BreaksLikeTheCpu) {
  if (!have_gpu()) GTEST_SKIP() << "no CUDA device";
  // Through fracture the trajectories may part at round-off, but the first break and the broken
  // count at the end of a short run should agree.
  const std::string dir = test::scratch_dir("gpu_breaks");
  for (const char* b : {"cpu", "gpu"}) fs::create_directories(dir + "/" + b);
  test::run_script(test::pulled_lattice(dir, dir + "/cpu", 41, 23, "leb 1 1 1.05", 0.05) + "run 0.1 2000\n",
                   BackendChoice::cpu);
  test::run_script(test::pulled_lattice(dir, dir + "/gpu", 41, 23, "leb 1 1 1.05", 0.05) + "run 0.1 2000\n",
                   BackendChoice::cuda);
  const auto tc = test::read_thermo(dir + "/cpu/thermo.csv"), tg = test::read_thermo(dir + "/gpu/thermo.csv");
  size_t first_c = 0, first_g = 0;
  while (tc.at("broken")[first_c] == 0) ++first_c;
  while (tg.at("broken")[first_g] == 0) ++first_g;
  EXPECT_EQ(first_c, first_g);
  EXPECT_EQ(tc.at("broken")[first_c], tg.at("broken")[first_g]);
}

TEST(Gpu, FusedStepGivesTheTwoPassStepsBitsAndTheCpusThroughFracture) {
  if (!have_gpu()) GTEST_SKIP() << "no CUDA device";
  // The GPU's fused step against its two-pass step and against the CPU backend, through
  // fracture: with no contraction into FMAs (culsm_src/CMakeLists.txt) all three give the same bits.
  const std::string dir = test::scratch_dir("gpu_fused");
  for (const char* b : {"fused", "two", "cpu"}) fs::create_directories(dir + "/" + b);
  const std::string run = "run 0.1 2000\n";
  const Session f = test::run_script(test::pulled_lattice(dir, dir + "/fused", 41, 23, "leb 1 1 1.05", 0.05) + run,
                                     BackendChoice::cuda, 1, StepChoice::fused);
  const Session t = test::run_script(test::pulled_lattice(dir, dir + "/two", 41, 23, "leb 1 1 1.05", 0.05) + run,
                                     BackendChoice::cuda, 1, StepChoice::two_pass);
  test::run_script(test::pulled_lattice(dir, dir + "/cpu", 41, 23, "leb 1 1 1.05", 0.05) + run, BackendChoice::cpu);
  ASSERT_NE(f.provenance.find("fused"), std::string::npos) << f.provenance;
  ASSERT_NE(t.provenance.find("two-pass"), std::string::npos) << t.provenance;
  for (int step = 0; step <= 2000; step += 250) {
    const std::string name = "/d." + std::to_string(step);
    EXPECT_EQ(test::read_file(dir + "/fused" + name), test::read_file(dir + "/two" + name)) << "step " << step;
    EXPECT_EQ(test::read_file(dir + "/fused" + name), test::read_file(dir + "/cpu" + name)) << "step " << step;
  }
  EXPECT_GT(test::read_thermo(dir + "/fused/thermo.csv").at("broken").back(), 10.0);
}

TEST(Gpu, MixedPrecisionGivesTheCpusMixedBits) {
  if (!have_gpu()) GTEST_SKIP() << "no CUDA device";
  // --precision mixed runs the same bodies on both backends (float32 storage, float64
  // arithmetic, no FMA): the same bits through fracture, as in float64.
  const std::string dir = test::scratch_dir("gpu_mixed");
  for (const char* b : {"gpu", "cpu"}) fs::create_directories(dir + "/" + b);
  const std::string run = "run 0.1 2000\n";
  const Session g = test::run_script(test::pulled_lattice(dir, dir + "/gpu", 41, 23, "leb 1 1 1.05", 0.05) + run,
                                     BackendChoice::cuda, 1, StepChoice::automatic, Precision::mixed);
  test::run_script(test::pulled_lattice(dir, dir + "/cpu", 41, 23, "leb 1 1 1.05", 0.05) + run, BackendChoice::cpu, 2,
                   StepChoice::fused, Precision::mixed);
  ASSERT_NE(g.provenance.find("precision mixed"), std::string::npos) << g.provenance;
  for (int step = 0; step <= 2000; step += 250) {
    const std::string name = "/d." + std::to_string(step);
    EXPECT_EQ(test::read_file(dir + "/gpu" + name), test::read_file(dir + "/cpu" + name)) << "step " << step;
  }
  EXPECT_GT(test::read_thermo(dir + "/gpu/thermo.csv").at("broken").back(), 10.0);
}

TEST(Gpu, PersistentStepGivesTheFusedStepsBitsThroughFracture) {
  if (!have_gpu()) GTEST_SKIP() << "no CUDA device";
  // One cooperative kernel per batch (strided; register-resident at 8, 4, 2 and 1 threads per
  // particle; in one thread-block cluster with the positions in distributed shared memory: 943
  // particles over 16 blocks, so most neighbours of a block's edge rows live in another block)
  // against the graph of one kernel per step, in float64 and mixed precision (resident and
  // cluster run mixed as persistent), through fracture: the same arithmetic in the same order,
  // so the same bits.
  const std::string dir = test::scratch_dir("gpu_persistent");
  const std::string run = "run 0.1 2000\n";
  const auto rows = [](const std::string& csv) { return csv.substr(csv.find('\n') + 1); };  // after provenance
  struct Variant {
    const char* name;
    StepChoice step;
    int lanes;
  };
  const Variant variants[] = {{"persistent", StepChoice::persistent, 0},
                              {"resident", StepChoice::resident, 0},
                              {"resident4", StepChoice::resident, 4},
                              {"resident2", StepChoice::resident, 2},
                              {"resident1", StepChoice::resident, 1},
                              {"cluster", StepChoice::cluster, 0}};
  for (const Precision pr : {Precision::float64, Precision::mixed}) {
    const std::string tag = pr == Precision::mixed ? "mixed" : "float64";
    const auto out = [&](const char* b) { return dir + "/" + tag + b; };
    fs::create_directories(out("fused"));
    test::run_script(test::pulled_lattice(dir, out("fused"), 41, 23, "leb 1 1 1.05", 0.05) + run, BackendChoice::cuda,
                     1, StepChoice::fused, pr);
    for (const auto& [b, step, lanes] : variants) {
      fs::create_directories(out(b));
      const Session ps = test::run_script(test::pulled_lattice(dir, out(b), 41, 23, "leb 1 1 1.05", 0.05) + run,
                                          BackendChoice::cuda, 1, step, pr, lanes);
      const char* expected = pr == Precision::mixed || step == StepChoice::persistent ? "persistent"
                             : step == StepChoice::resident                          ? "persistent resident"
                                                                                     : "persistent cluster";
      ASSERT_NE(ps.provenance.find(expected), std::string::npos) << ps.provenance;
      for (int s = 0; s <= 2000; s += 250) {
        const std::string name = "/d." + std::to_string(s);
        EXPECT_EQ(test::read_file(out(b) + name), test::read_file(out("fused") + name)) << tag << " " << b << " step " << s;
      }
      EXPECT_EQ(rows(test::read_file(out(b) + "/thermo.csv")), rows(test::read_file(out("fused") + "/thermo.csv")))
          << tag << " " << b;
    }
    EXPECT_GT(test::read_thermo(out("fused") + "/thermo.csv").at("broken").back(), 10.0) << tag;
  }
}

TEST(Gpu, PersistentStepGivesTheFusedStepsBitsForEveryBatchLength) {
  if (!have_gpu()) GTEST_SKIP() << "no CUDA device";
  // Runs (so batches) of 1 to 6 steps, the state written after each: odd and even lengths end
  // on different position buffers, length 1 has no fused step at all.
  const std::string dir = test::scratch_dir("gpu_persistent_lengths");
  for (const char* b : {"persistent", "resident", "resident4", "resident2", "resident1", "cluster", "fused"})
    fs::create_directories(dir + "/" + b);
  const auto script = [&](const std::string& out) {
    std::string s = test::pulled_lattice(dir, out, 41, 23, "leb 1 1 1.05", 0.05);
    for (int len = 1; len <= 6; ++len) s += "run 0.1 " + std::to_string(len) + "\nwrite_data " + out + "/w." + std::to_string(len) + "\n";
    return s;
  };
  test::run_script(script(dir + "/persistent"), BackendChoice::cuda, 1, StepChoice::persistent);
  test::run_script(script(dir + "/resident"), BackendChoice::cuda, 1, StepChoice::resident);
  run_resident_lanes(script, dir);
  test::run_script(script(dir + "/cluster"), BackendChoice::cuda, 1, StepChoice::cluster);
  test::run_script(script(dir + "/fused"), BackendChoice::cuda, 1, StepChoice::fused);
  for (const char* b : {"persistent", "resident", "resident4", "resident2", "resident1", "cluster"})
    for (int len = 1; len <= 6; ++len) {
      const std::string name = "/w." + std::to_string(len);
      EXPECT_EQ(test::read_file(dir + "/" + b + name), test::read_file(dir + "/fused" + name))
          << b << " after a batch of " << len << " steps";
    }
}

TEST(Gpu, ClusterStepLeavesAScenePastOneClusterToTheResidentStep) {
  if (!have_gpu()) GTEST_SKIP() << "no CUDA device";
  // 120 x 110 = 13,200 particles: more than one cluster's 16 x 768 threads, so --step cluster runs
  // the resident step (and says so), with the fused step's bits.
  const std::string dir = test::scratch_dir("gpu_cluster_fallback");
  for (const char* b : {"cluster", "fused"}) fs::create_directories(dir + "/" + b);
  const std::string run = "run 0.1 500\n";
  const Session cs = test::run_script(test::pulled_lattice(dir, dir + "/cluster", 120, 110, "leb 1 1 1.02", 0.05) + run,
                                      BackendChoice::cuda, 1, StepChoice::cluster);
  EXPECT_NE(cs.provenance.find("persistent resident"), std::string::npos) << cs.provenance;
  test::run_script(test::pulled_lattice(dir, dir + "/fused", 120, 110, "leb 1 1 1.02", 0.05) + run, BackendChoice::cuda,
                   1, StepChoice::fused);
  EXPECT_EQ(test::read_file(dir + "/cluster/d.500"), test::read_file(dir + "/fused/d.500"));
}

TEST(Gpu, PersistentStepStridesOverMoreParticlesThanTheCardHoldsThreads) {
  if (!have_gpu()) GTEST_SKIP() << "no CUDA device";
  // 640 x 640 = 410k particles: more than the co-resident threads of a cooperative grid on an
  // H100/H200 (132 SMs x 2048), so each thread steps several particles between barriers.
  const std::string dir = test::scratch_dir("gpu_persistent_large");
  for (const char* b : {"persistent", "fused"}) fs::create_directories(dir + "/" + b);
  const std::string run = "run 0.1 500\n";
  test::run_script(test::pulled_lattice(dir, dir + "/persistent", 640, 640, "leb 1 1 1.02", 0.05) + run,
                   BackendChoice::cuda, 1, StepChoice::persistent);
  test::run_script(test::pulled_lattice(dir, dir + "/fused", 640, 640, "leb 1 1 1.02", 0.05) + run,
                   BackendChoice::cuda, 1, StepChoice::fused);
  for (int step : {250, 500})
    EXPECT_EQ(test::read_file(dir + "/persistent/d." + std::to_string(step)),
              test::read_file(dir + "/fused/d." + std::to_string(step))) << "step " << step;
  const auto broken = test::read_thermo(dir + "/persistent/thermo.csv").at("broken");
  ASSERT_FALSE(broken.empty());
  EXPECT_GT(broken.back(), 0.0);
}

TEST(Gpu, ThreeDimensionalPersistentStepsGiveTheCpusBitsThroughFracture) {
  if (!have_gpu()) GTEST_SKIP() << "no CUDA device";
  // A 14 x 7 x 6 simple cubic block, nearest neighbours only (6 slots: the compiled 3D width, so
  // the register-resident persistent kernel at D = 3), one face held and the opposite one pulled
  // until springs break: resident (8, 4, 2 and 1 threads per particle), cluster, persistent, fused
  // (graph) and the CPU give the same positions and velocities, bit for bit. The thermo rows are
  // the same bits on the GPU; the CPU sums its reductions (energies, clamp reactions) in another
  // order, so there they agree to round-off.
  const std::string dir = test::scratch_dir("gpu_3d");
  test::write_cubic_block(dir + "/cube.data", 14, 7, 6, 0.01);
  std::string bonds;
  for (const char* pair : {"1 1", "1 2", "1 3", "2 2", "3 3"}) bonds += std::string("create_bonds ") + pair + " 1 0.9 1.1\n";
  const auto script = [&](const std::string& out) {
    fs::create_directories(out);
    return "read_data " + dir + "/cube.data\n" + bonds + "bond 1 leb 1 1 1.04\nfix 2 0 0 0\nfix 3 0.02 0 0\nthermo 100 " +
           out + "/thermo.csv\ndump " + out + "/d.%d 500 id x y z vx vy vz\nrun 0.1 3000\n";
  };
  const Session rs = test::run_script(script(dir + "/resident"), BackendChoice::cuda, 1, StepChoice::resident);
  ASSERT_NE(rs.provenance.find("persistent resident"), std::string::npos) << rs.provenance;
  const Session cs = test::run_script(script(dir + "/cluster"), BackendChoice::cuda, 1, StepChoice::cluster);
  ASSERT_NE(cs.provenance.find("persistent cluster"), std::string::npos) << cs.provenance;
  run_resident_lanes(script, dir);
  test::run_script(script(dir + "/persistent"), BackendChoice::cuda, 1, StepChoice::persistent);
  test::run_script(script(dir + "/fused"), BackendChoice::cuda, 1, StepChoice::fused);
  test::run_script(script(dir + "/cpu"), BackendChoice::cpu, 2, StepChoice::fused);
  const auto rows = [](const std::string& csv) { return csv.substr(csv.find('\n') + 1); };  // after provenance
  for (const char* other : {"resident4", "resident2", "resident1", "cluster", "persistent", "fused", "cpu"}) {
    if (std::string(other) != "cpu") {
      EXPECT_EQ(rows(test::read_file(dir + "/resident/thermo.csv")), rows(test::read_file(dir + "/" + other + "/thermo.csv")))
          << other;
    }
    for (int step = 0; step <= 3000; step += 500)
      EXPECT_EQ(test::read_file(dir + "/resident/d." + std::to_string(step)),
                test::read_file(dir + "/" + other + "/d." + std::to_string(step))) << other << " step " << step;
  }
  // Against the CPU: each column within 1e-12 of its largest magnitude (a sum of ~1500 terms in
  // another order differs by a few ulps of its scale: measured at most 4.9e-15, pe, on an H100),
  // the counts exactly.
  const auto tg = test::read_thermo(dir + "/resident/thermo.csv"), tc = test::read_thermo(dir + "/cpu/thermo.csv");
  ASSERT_EQ(tg.size(), tc.size());
  for (const auto& [column, g] : tg) {
    const auto& c = tc.at(column);
    ASSERT_EQ(g.size(), c.size()) << column;
    double scale = 0.0;
    for (double v : c) scale = std::max(scale, std::abs(v));
    for (std::size_t r = 0; r < g.size(); ++r)
      EXPECT_LE(std::abs(g[r] - c[r]), 1e-12 * scale) << column << " row " << r;
  }
  EXPECT_EQ(tg.at("broken"), tc.at("broken"));
  EXPECT_GT(tg.at("broken").back(), 10.0);
}

TEST(Gpu, ResidentGridSpreadsItsThreadsEvenlyOverTheSms) {
#ifndef CULSM_TEST_CUDA_RUNTIME
  GTEST_SKIP() << "built without CUDA";
#else
  if (!have_gpu()) GTEST_SKIP() << "no CUDA device";
  // 2D lattices at 2-8 threads per particle run at most one block per SM, each an even share of
  // the threads in whole warps and no fewer than 256 (fit_resident). A failure here is a slower
  // step, not wrong bits: the spread build of the kernel (80 registers) spilled, so the lanes ran
  // in blocks of 256, several per SM. 943 particles at 8, 4 and 2 lanes (below the floor of 256);
  // 13,200 at auto's lanes (4 on 132 SMs, 8 being over 768 threads per SM; blocks of 416, the
  // fused step's bits in ClusterStepLeavesAScenePastOneClusterToTheResidentStep) and at 2. (With
  // --lanes 8 that scene runs 8 lanes in 413 blocks of 256: the most lanes the card holds, as
  // --lanes asks, though no spread block holds them.)
  cudaDeviceProp prop{};
  ASSERT_EQ(cudaGetDeviceProperties(&prop, 0), cudaSuccess);
  const std::string dir = test::scratch_dir("gpu_spread");
  const std::regex shape(R"(\((\d+) threads per particle, (\d+) blocks of (\d+) threads, spread\))");
  struct Case {
    int nx, ny, lanes;  // lanes 0: auto
  };
  for (const auto& [nx, ny, lanes] : {Case{41, 23, 8}, Case{41, 23, 4}, Case{41, 23, 2}, Case{120, 110, 0}, Case{120, 110, 2}}) {
    const Session s = test::run_script(test::pulled_lattice(dir, dir, nx, ny, "leb 1 1 1.05", 0.05) + "run 0.1 10\n",
                                       BackendChoice::cuda, 1, StepChoice::resident, Precision::float64, lanes);
    const std::string report = s.backend->memory_report();
    std::smatch m;
    ASSERT_TRUE(std::regex_search(report, m, shape)) << report;
    const int64_t g = std::stoll(m[1]), blocks = std::stoll(m[2]), block = std::stoll(m[3]);
    const int64_t threads = s.sys.n() * g;
    int64_t auto_lanes = 2;  // the most whose threads are at most 768 per SM (4 on 132 SMs)
    for (const int64_t l : {8, 4})
      if (s.sys.n() * l <= int64_t{768} * prop.multiProcessorCount) {
        auto_lanes = l;
        break;
      }
    EXPECT_EQ(g, lanes > 0 ? lanes : auto_lanes) << report;
    EXPECT_LE(blocks, prop.multiProcessorCount) << report;
    EXPECT_EQ(block % 32, 0) << report;
    EXPECT_GE(block, 256) << report;
    EXPECT_GE(blocks * block, threads) << report;        // every thread has its place
    EXPECT_LT((blocks - 1) * block, threads) << report;  // and no block is empty
    if (block > 256) {  // the even share, rounded up to a warp
      EXPECT_LT(block - 32, (threads + prop.multiProcessorCount - 1) / prop.multiProcessorCount) << report;
    }
  }
#endif
}

TEST(Gpu, SceneThatDoesNotFitIsRefusedBeforeAllocating) {
#ifndef CULSM_TEST_CUDA_RUNTIME
  GTEST_SKIP() << "built without CUDA";
#else
  if (!have_gpu()) GTEST_SKIP() << "no CUDA device";
  // Fill the card but 48 MiB, then load a 250k-particle lattice (~90 MB on the GPU): the backend
  // must refuse it with exit code 5 and a message giving both numbers, not fail inside cudaMalloc.
  size_t free_b = 0, total_b = 0;
  ASSERT_EQ(cudaMemGetInfo(&free_b, &total_b), cudaSuccess);
  constexpr size_t kLeft = size_t(48) << 20;
  void* hog = nullptr;
  ASSERT_EQ(cudaMalloc(&hog, free_b - kLeft), cudaSuccess);
  const std::string dir = test::scratch_dir("gpu_nofit");
  std::string message;
  int code = 0;
  try {
    test::run_script(test::pulled_lattice(dir, dir, 500, 500, "leb 1 1 1.05", 0.05) + "run 0.1 10\n",
                     BackendChoice::cuda);
  } catch (const Error& e) {
    message = e.what();
    code = e.code();
  }
  cudaFree(hog);
  EXPECT_EQ(code, kExitResource) << message;
  EXPECT_NE(message.find("needs"), std::string::npos) << message;
  EXPECT_NE(message.find("GiB free"), std::string::npos) << message;
#endif
}

TEST(Gpu, QuasistaticGivesTheCpusBitsThroughFracture) {
  if (!have_gpu()) GTEST_SKIP() << "no CUDA device";
  // FIRE's reductions (v.f, |v|, |f|, energy) decide every iteration's step, so the GPU must sum
  // them in the CPU's tree: 800 particles make 4 reduction blocks and a second level. Through
  // fracture, both breaking policies, the GPU's two steps' models against the CPU, to the bit
  // (a loose FTOL keeps the CPU's share short: the bits do not depend on it).
  const std::string dir = test::scratch_dir("gpu_quasistatic");
  test::write_lattice(test::triangular_lattice(40, 20, 1, 2), dir + "/lat.data");
  for (const std::string policy : {"one", "all"}) {
    const auto script = [&](const std::string& out) {
      fs::create_directories(out);
      return "read_data " + dir + "/lat.data\nbond 1 leb 1 1 1.05\nfix 2 0 0 0\nfix 3 1 0 0\nmin_modify break " +
             policy + "\nthermo 1 " + out + "/thermo.csv\ndump " + out + "/d.%d 5 id type x y sxx syy sxy\n" +
             "quasistatic 0.08 26 1e-5 5000\nwrite_data " + out + "/final.data\n";
    };
    const std::string cpu = dir + "/cpu-" + policy, gpu = dir + "/gpu-" + policy, two = dir + "/two-" + policy;
    test::run_script(script(cpu), BackendChoice::cpu);
    test::run_script(script(gpu), BackendChoice::cuda);
    test::run_script(script(two), BackendChoice::cuda, 1, StepChoice::two_pass);
    const auto rows = [](const std::string& path) {
      const std::string csv = test::read_file(path);
      return csv.substr(csv.find('\n'));  // past the provenance line
    };
    ASSERT_GT(test::read_thermo(cpu + "/thermo.csv").at("broken").back(), 10.0) << policy;
    for (const std::string& other : {gpu, two}) {
      EXPECT_EQ(rows(other + "/thermo.csv"), rows(cpu + "/thermo.csv")) << other;
      EXPECT_EQ(test::read_file(other + "/final.data"), test::read_file(cpu + "/final.data")) << other;
      for (int step = 0; step <= 25; step += 5)
        EXPECT_EQ(test::read_file(other + "/d." + std::to_string(step)), test::read_file(cpu + "/d." + std::to_string(step)))
            << other << " step " << step;
    }
  }
}

TEST(Gpu, QuasistaticResumesBitwiseOnTheGpu) {
  if (!have_gpu()) GTEST_SKIP() << "no CUDA device";
  const std::string dir = test::scratch_dir("gpu_quasistatic_restart");
  test::write_lattice(test::triangular_lattice(40, 20, 1, 2), dir + "/lat.data");
  const std::string head = "read_data " + dir + "/lat.data\nbond 1 leb 1 1 1.05\nfix 2 0 0 0\nfix 3 1 0 0\n";
  for (const char* d : {"/whole", "/part"}) fs::create_directories(dir + d);
  test::run_script(head + "thermo 1 " + dir + "/whole/t.csv\nquasistatic 0.08 24 1e-6 20000\nwrite_data " + dir +
                       "/whole/final.data\n",
                   BackendChoice::cuda);
  test::run_script(head + "thermo 1 " + dir + "/part/t.csv\nrestart " + dir + "/part/cp.%d 19\nquasistatic 0.08 19 1e-6 20000\n",
                   BackendChoice::cuda);
  test::run_script("read_restart " + dir + "/part/cp.19\nthermo 1 " + dir + "/part/t.csv\nquasistatic 0.08 24 1e-6 20000 upto\n"
                   "write_data " + dir + "/part/final.data\n",
                   BackendChoice::cuda);
  EXPECT_EQ(test::read_file(dir + "/part/t.csv"), test::read_file(dir + "/whole/t.csv"));
  EXPECT_EQ(test::read_file(dir + "/part/final.data"), test::read_file(dir + "/whole/final.data"));
}
