// Faults the engine must survive without losing results: a run killed and resumed from a
// checkpoint (the checkpoint carries the thermo CSV), outputs published while they grow, corrupt
// checkpoints, and scenes that do not fit in host memory. The process-level versions (SIGKILL,
// full disks, ulimit) are in tests/faults/.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <csignal>
#include <filesystem>
#include <cstring>
#include <fstream>

#include "io/atomic_file.hpp"
#include "io/data_file.hpp"
#include "io/errors.hpp"
#include "io/restart.hpp"
#include "model/host_memory.hpp"
#include "scenes.hpp"
#include "support.hpp"

using namespace culsm;
namespace fs = std::filesystem;

namespace {

const char* kSpring = "leb 1 1 1.05";

// Every file in dir whose name contains ".tmp-" (AtomicFile's temporaries).
int temporaries(const std::string& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir))
    n += e.path().filename().string().find(".tmp-") != std::string::npos;
  return n;
}

// The full run writes checkpoints every 500 steps into DIR/full and returns its script.
std::string full_run(const std::string& dir) {
  fs::create_directories(dir + "/full");
  return test::pulled_lattice(dir, dir + "/full", 41, 23, kSpring, 0.05) + "restart " + dir + "/full/ck.%d 500\n" +
         "run 0.1 2000\n";
}

std::string resume_script(const std::string& checkpoint, const std::string& out) {
  fs::create_directories(out);
  return "read_restart " + checkpoint + "\nthermo 50 " + out + "/thermo.csv\nrun 0.1 2000 upto\n";
}

template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(AtomicFile, PublishShowsCompleteContentWhileWritingGoesOn) {
  const std::string dir = test::scratch_dir("faults_publish");
  const std::string path = dir + "/grows.csv";
  {
    AtomicFile f(path);
    f << "a,b\n1,2\n";
    f.publish();
    EXPECT_EQ(test::read_file(path), "a,b\n1,2\n");
    f << "3,4\n";
    EXPECT_EQ(test::read_file(path), "a,b\n1,2\n");  // unpublished rows stay in the temporary
    EXPECT_EQ(f.contents(), "a,b\n1,2\n3,4\n");
    EXPECT_EQ(temporaries(dir), 1);  // the live temporary; the published copy was renamed
  }
  // Never committed (an error ended the script): the last published state stays, nothing else.
  EXPECT_EQ(test::read_file(path), "a,b\n1,2\n");
  EXPECT_EQ(temporaries(dir), 0);
}

TEST(AtomicFile, AFailedWriteIsNeverPublished) {
  // ulimit -f 64 with SIGXFSZ ignored: the write past 64 bytes fails with EFBIG and leaves a
  // partial line in the temporary, which must not reach the final name.
  const std::string dir = test::scratch_dir("faults_efbig");
  const std::string path = dir + "/grows.csv";
  rlimit old{};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old), 0);
  const auto previous = std::signal(SIGXFSZ, SIG_IGN);
  rlimit small = old;
  small.rlim_cur = 64;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string first, second;
  {
    AtomicFile f(path);
    f << "step,pe\n0,1\n";
    f.publish();
    f << std::string(100, '9') << '\n';
    first = error_of([&] { f.flush(); });
    second = error_of([&] { f.publish(); });
  }
  setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, previous);
  EXPECT_EQ(first, path + ": write failed: " + std::strerror(EFBIG));
  EXPECT_EQ(second, first);
  EXPECT_EQ(test::read_file(path), "step,pe\n0,1\n");
  EXPECT_EQ(temporaries(dir), 0);
}

TEST(Checkpoint, CarriesTheThermoRowsUpToItsStep) {
  const std::string dir = test::scratch_dir("faults_carry");
  test::run_script(full_run(dir));
  const Checkpoint cp = read_restart(dir + "/full/ck.1000");
  EXPECT_EQ(cp.sys.step, 1000);
  const std::string all = test::read_file(dir + "/full/thermo.csv");
  // The rows of steps 0..1000: a prefix of the final CSV that ends with the row of step 1000.
  ASSERT_FALSE(cp.thermo_csv.empty());
  EXPECT_EQ(all.compare(0, cp.thermo_csv.size(), cp.thermo_csv), 0);
  const std::string last = cp.thermo_csv.substr(cp.thermo_csv.rfind('\n', cp.thermo_csv.size() - 2) + 1);
  EXPECT_EQ(last.substr(0, 5), "1000,");
}

TEST(Checkpoint, ResumeFromAnOlderCheckpointDropsTheLaterRows) {
  // The CSV on disk already has rows to step 2000; resuming at 500 must not keep them twice.
  const std::string dir = test::scratch_dir("faults_older");
  test::run_script(full_run(dir));
  const std::string before = test::read_file(dir + "/full/thermo.csv");
  test::run_script(resume_script(dir + "/full/ck.500", dir + "/full"));
  EXPECT_EQ(test::read_file(dir + "/full/thermo.csv"), before);
}

TEST(Checkpoint, ResumeWithAnotherThreadCountSaysSoAndKeepsTheRows) {
  const std::string dir = test::scratch_dir("faults_threads");
  test::run_script(full_run(dir));
  test::run_script(resume_script(dir + "/full/ck.1500", dir + "/resumed"), BackendChoice::cpu, 2);
  const std::string full = test::read_file(dir + "/full/thermo.csv");
  const std::string resumed = test::read_file(dir + "/resumed/thermo.csv");
  const std::string first_full = full.substr(0, full.find('\n'));
  const std::string first_resumed = resumed.substr(0, resumed.find('\n'));
  EXPECT_EQ(first_resumed.rfind(first_full + "; resumed at step 1500 by culsm ", 0), 0u) << first_resumed;
  EXPECT_NE(first_resumed.find("threads 2"), std::string::npos) << first_resumed;
  // Results do not depend on the thread count: the rows are the same bits.
  EXPECT_EQ(resumed.substr(resumed.find('\n')), full.substr(full.find('\n')));
}

TEST(Checkpoint, ResumedScriptWithOtherThermoColumnsFailsNamingTheCheckpoint) {
  const std::string dir = test::scratch_dir("faults_columns");
  test::run_script(full_run(dir));
  const std::string ck = dir + "/full/ck.1000";
  fs::create_directories(dir + "/other");
  const std::string msg = error_of([&] {
    test::run_script("read_restart " + ck + "\nfix 1 0 NULL NULL\nthermo 50 " + dir +
                     "/other/thermo.csv\nrun 0.1 1100 upto\n");
  });
  EXPECT_EQ(msg.rfind(ck + ": the checkpointed run's thermo columns '", 0), 0u) << msg;
  EXPECT_FALSE(fs::exists(dir + "/other/thermo.csv"));
}

TEST(Checkpoint, FormatOneIsStillReadAndCarriesNoRows) {
  // A format-1 file is a format-3 file without the trailing thermo text, the quasi-static
  // predictor's three (here empty) arrays and its tally, version field 1.
  const std::string dir = test::scratch_dir("faults_v1");
  test::run_script(full_run(dir));
  const Checkpoint v2 = read_restart(dir + "/full/ck.1000");
  std::string bytes = test::read_file(dir + "/full/ck.1000");
  bytes.resize(bytes.size() - v2.thermo_csv.size() - sizeof(uint64_t) - 3 * sizeof(uint64_t) -
               sizeof(QuasiStaticTally));
  const uint32_t one = 1;
  bytes.replace(8, sizeof one, reinterpret_cast<const char*>(&one), sizeof one);
  test::write_file(dir + "/v1.restart", bytes);
  const Checkpoint v1 = read_restart(dir + "/v1.restart");
  EXPECT_TRUE(v1.thermo_csv.empty());
  EXPECT_EQ(v1.sys.x, v2.sys.x);
  EXPECT_EQ(v1.sys.cutoff_code, v2.sys.cutoff_code);
}

TEST(Checkpoint, CorruptLengthsAndTrailingBytesAreInputErrors) {
  const std::string dir = test::scratch_dir("faults_corrupt");
  test::run_script(full_run(dir));
  const std::string good = test::read_file(dir + "/full/ck.500");
  // The first array length (particle ids) follows magic, version, dim and the box.
  const size_t at = 8 + sizeof(uint32_t) + sizeof(int) + sizeof(Box);
  std::string huge = good;
  const uint64_t n = uint64_t{1} << 40;
  huge.replace(at, sizeof n, reinterpret_cast<const char*>(&n), sizeof n);
  test::write_file(dir + "/huge.restart", huge);
  const std::string m1 = error_of([&] { read_restart(dir + "/huge.restart"); });
  EXPECT_NE(m1.find(": corrupt checkpoint (an array of 1099511627776 elements, "), std::string::npos) << m1;
  test::write_file(dir + "/trailing.restart", good + "x");
  EXPECT_EQ(error_of([&] { read_restart(dir + "/trailing.restart"); }),
            dir + "/trailing.restart: corrupt checkpoint (1 bytes after the last field)");
  test::write_file(dir + "/short.restart", good.substr(0, good.size() - 3));
  // The last field is a fixed-size record: a short file ends inside it.
  EXPECT_EQ(error_of([&] { read_restart(dir + "/short.restart"); }), dir + "/short.restart: truncated checkpoint");
}

TEST(HostMemory, AvailableMemoryIsFoundAndBounded) {
  const HostMemory m = available_host_memory();
  ASSERT_FALSE(m.limit.empty()) << "no limit read (is /proc mounted?)";
  EXPECT_GT(m.bytes, uint64_t{1} << 20);
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  uint64_t total_kb = 0;
  while (meminfo >> key >> total_kb && key != "MemTotal:") meminfo.ignore(256, '\n');
  EXPECT_LE(m.bytes, total_kb * 1024);
}

TEST(HostMemory, EstimateCoversTheHostStateOfALoadedScene) {
  const std::string dir = test::scratch_dir("faults_estimate");
  test::write_lattice(test::triangular_lattice(40, 30, 1, 2), dir + "/lat.data");
  const System sys = read_data_file(dir + "/lat.data");
  auto bytes = [](const auto& v) { return static_cast<uint64_t>(v.size() * sizeof(v[0])); };
  uint64_t state = bytes(sys.id) + bytes(sys.type) + bytes(sys.si) + bytes(sys.sj) + bytes(sys.stype) + bytes(sys.k) +
                   bytes(sys.r0) + bytes(sys.cutoff_code);
  for (int c = 0; c < 3; ++c) state += bytes(sys.x[c]) + bytes(sys.v[c]) + bytes(sys.f[c]);
  const uint64_t need = scene_host_bytes(sys.n(), sys.m());
  // The state itself, plus a backend copy that is smaller than the state (2D, no ids).
  EXPECT_GT(need, state);
  EXPECT_LT(need, 2 * state);
}

TEST(HostMemory, ASceneThatCannotFitIsRefusedWithBothNumbers) {
  const std::string msg = error_of([] { require_host_memory(uint64_t{1} << 62, "scene.data: 1 atoms"); });
  EXPECT_EQ(msg.rfind("scene.data: 1 atoms needs at least 4398046511104 MiB of host memory, ", 0), 0u) << msg;
  EXPECT_NE(msg.find(" MiB are available ("), std::string::npos) << msg;
  try {
    require_host_memory(uint64_t{1} << 62, "x");
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), kExitResource);
  }
  EXPECT_NO_THROW(require_host_memory(1 << 20, "a small scene"));
}

TEST(HostMemory, DataFileHeaderTooLargeIsRefusedBeforeReadingTheAtoms) {
  // 2e9 atoms and bonds need at least 430 GB: refused unless this machine has that much free.
  const uint64_t need = scene_host_bytes(2'000'000'000, 2'000'000'000);
  if (available_host_memory().bytes >= need) GTEST_SKIP() << "this machine has the memory for the scene";
  const std::string dir = test::scratch_dir("faults_header");
  test::write_file(dir + "/big.data", "t\n\n2000000000 atoms\n2000000000 bonds\n1 atom types\n1 bond types\n\n"
                                      "0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\nAtoms\n\n1 1 1 0 0 0\n");
  const std::string msg = error_of([&] { read_data_file(dir + "/big.data"); });
  const std::string want = dir + "/big.data: a scene of 2000000000 atoms and 2000000000 bonds needs at least ";
  EXPECT_EQ(msg.rfind(want, 0), 0u) << msg;
}
