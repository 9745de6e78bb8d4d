// Data files: write_data writes every spring that is not broken (those of types without a `bond`
// definition too), so a written file continues a run bit for bit; the reader refuses an impossible
// header before it reads the rest of the file.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <future>
#include <thread>

#include "io/data_file.hpp"
#include "io/errors.hpp"
#include "model/host_memory.hpp"
#include "support.hpp"

using namespace culsm;

namespace {

std::string after_title(const std::string& text) { return text.substr(text.find('\n')); }

// A lattice whose second-neighbour springs (type 2) come from create_bonds.
std::string two_spring_types(const std::string& dir) {
  test::write_lattice(test::triangular_lattice(12, 6, 1, 1), dir + "/lat.data", 3, 2);
  return "read_data " + dir + "/lat.data\ncreate_bonds 1 1 2 1.7 1.75\n";
}

const std::string kModel = "bond 1 leb 1 1 1.05\nbond 2 leb 0.5 1.7320508075688772 1.8\nfix 2 0 0 0\nfix 3 0.05 0 0\n";

// The error read_data_file throws for PATH ("" when none).
std::string read_error(const std::string& path, int* code = nullptr) {
  return test::error_of([&] { read_data_file(path); }, code);
}

}  // namespace

TEST(WriteData, KeepsSpringsOfTypesWithoutABondDefinition) {
  const std::string dir = test::scratch_dir("write_data_undefined");
  const Session s = test::run_script(two_spring_types(dir) + "write_data " + dir + "/none.data\nbond 1 leb 1 1 1.05\n"
                                     "write_data " + dir + "/one.data\n");
  ASSERT_GT(std::count(s.sys.stype.begin(), s.sys.stype.end(), 2), 0);
  for (const char* name : {"/none.data", "/one.data"}) {
    const System back = read_data_file(dir + name);
    EXPECT_EQ(back.m(), s.sys.m()) << name;
    EXPECT_EQ(back.stype, s.sys.stype) << name;
  }
}

TEST(WriteData, AWrittenModelContinuesTheRunBitForBit) {
  // The same run from the script's own model, and from the model written before any `bond`.
  const std::string dir = test::scratch_dir("write_data_restart");
  test::run_script(two_spring_types(dir) + kModel + "run 0.05 400\nwrite_data " + dir + "/direct.data\n");
  test::run_script(two_spring_types(dir) + "write_data " + dir + "/model.data\n");
  test::run_script("read_data " + dir + "/model.data\n" + kModel + "run 0.05 400\nwrite_data " + dir + "/via.data\n");
  const std::string direct = test::read_file(dir + "/direct.data");
  EXPECT_EQ(after_title(test::read_file(dir + "/via.data")), after_title(direct));
  // The run broke springs, and broken springs are still left out.
  const System end = read_data_file(dir + "/direct.data");
  EXPECT_LT(end.m(), read_data_file(dir + "/model.data").m());
}

TEST(ReadData, AnImpossibleCountIsRefusedAtTheHeaderLine) {
  const std::string dir = test::scratch_dir("read_data_count");
  test::write_file(dir + "/huge.data", "t\n\n1000000000000 atoms\n1 atom types\n\n0 1 xlo xhi\n0 1 ylo yhi\n"
                                       "0 1 zlo zhi\n\nAtoms\n\n1 1 0 0 0\n");
  int code = 0;
  const auto t0 = std::chrono::steady_clock::now();
  const std::string msg = read_error(dir + "/huge.data", &code);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
  EXPECT_EQ(code, kExitInput);
  EXPECT_EQ(msg, dir + "/huge.data:10: more than 2^31 atoms or bonds");
}

TEST(ReadData, TheHeaderIsCheckedBeforeTheRestOfTheFileIsRead) {
  // A FIFO whose writer sends the header and one atom and then holds the pipe open: a reader that
  // read the whole file first would wait for the end (20 s here); this one refuses at the header.
  const std::string dir = test::scratch_dir("read_data_fifo");
  const bool memory_case = available_host_memory().bytes < scene_host_bytes(2'000'000'000, 0);
  for (const std::string atoms : {"1000000000000", "2000000000"}) {
    if (atoms == "2000000000" && !memory_case) continue;  // the machine could hold the scene
    const std::string fifo = dir + "/in" + atoms + ".data";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    std::promise<void> done;
    std::thread writer([&, f = done.get_future()] {
      std::ofstream out(fifo);
      out << "t\n\n" << atoms << " atoms\n1 atom types\n\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\nAtoms\n\n1 1 0 0 0\n"
          << std::flush;
      f.wait_for(std::chrono::seconds(20));
    });
    const auto t0 = std::chrono::steady_clock::now();
    int code = 0;
    const std::string msg = read_error(fifo, &code);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    done.set_value();
    writer.join();
    EXPECT_LT(seconds, 10.0) << msg;
    EXPECT_EQ(code, atoms == "2000000000" ? kExitResource : kExitInput) << msg;
    EXPECT_EQ(msg.rfind(fifo + (atoms == "2000000000" ? ": a scene of 2000000000 atoms" : ":10: more than 2^31"), 0), 0u)
        << msg;
  }
}
