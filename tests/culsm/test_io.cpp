// Data files, dumps and checkpoints: what LAMMPS users write must load, what culsm writes must
// load back exactly, and a malformed file fails at its line. (The full malformed-input corpus
// runs against the sanitizer build from tests/culsm/test_malformed.py.)
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>

#include "io/data_file.hpp"
#include "io/errors.hpp"
#include "io/tokens.hpp"
#include "model/create_bonds.hpp"
#include "scenes.hpp"
#include "support.hpp"

using namespace culsm;

TEST(DataFile, ReadsAtomicStyleNonContiguousIdsAndSectionsInAnyOrder) {
  const std::string dir = test::scratch_dir("io_atomic");
  test::write_file(dir + "/a.data",
                   "title line\n\n3 atoms   # counts\n2 atom types\n\n0 30 xlo xhi\n0 10 ylo yhi\n-1 1 zlo zhi\n\n"
                   "Velocities\n\n30 0.5 0 0\n7 0 -0.25 0\n12 0 0 0\n\n"
                   "Atoms # atomic\n\n30 2 20.0 1 0\n7 1 0 0 0 # first\n12 1 10 0.5 0\n\nMasses\n\n1 1.5\n2 2\n");
  const System sys = read_data_file(dir + "/a.data");
  ASSERT_EQ(sys.n(), 3);
  EXPECT_EQ(sys.id, (std::vector<int64_t>{7, 12, 30}));  // sorted by id
  EXPECT_EQ(sys.type, (std::vector<int32_t>{1, 1, 2}));
  EXPECT_EQ(sys.x[0][2], 20.0);
  EXPECT_EQ(sys.x[1][1], 0.5);
  EXPECT_EQ(sys.v[1][0], -0.25);  // id 7's vy
  EXPECT_EQ(sys.v[0][2], 0.5);
  EXPECT_EQ(sys.ptypes[1].mass, 1.5);
  EXPECT_EQ(sys.dim, 2);  // every z equal
  EXPECT_EQ(sys.m(), 0);
}

TEST(DataFile, BondStyleWithImageFlagsAndThreeDimensions) {
  const std::string dir = test::scratch_dir("io_bond");
  test::write_file(dir + "/b.data",
                   "t\n\n2 atoms\n1 bonds\n1 atom types\n1 bond types\n\n0 30 xlo xhi\n0 10 ylo yhi\n-1 1 zlo zhi\n\n"
                   "Masses\n\n1 1\n\nAtoms\n\n1 1 1 0 0 0 0 0 0\n2 1 1 1 0 0.5 0 0 0\n\nBonds\n\n1 1 2 1\n");
  const System sys = read_data_file(dir + "/b.data");
  EXPECT_EQ(sys.dim, 3);  // z differs
  ASSERT_EQ(sys.m(), 1);
  EXPECT_EQ(sys.id[sys.si[0]], 2);  // file order of the ends is kept
  EXPECT_EQ(sys.id[sys.sj[0]], 1);
}

TEST(DataFile, WriteDataRoundTripsExactly) {
  const std::string dir = test::scratch_dir("io_roundtrip");
  auto lat = test::triangular_lattice(7, 5, 1.0 / 3.0, 1);  // spacing 1/3: not exact in decimal
  test::write_lattice(lat, dir + "/lat.data");
  test::run_script("read_data " + dir + "/lat.data\nbond 1 leb 1 0.33333333333333331 1\nfix 2 0 0 0\n"
                   "fix 3 0.01 0 0\nrun 0.1 37\nwrite_data " + dir + "/out.data\n");
  const Session s = test::run_script("read_data " + dir + "/out.data\nbond 1 leb 1 0.33333333333333331 1\n"
                                     "write_data " + dir + "/again.data\n");
  EXPECT_EQ(test::read_file(dir + "/again.data").substr(test::read_file(dir + "/again.data").find('\n')),
            test::read_file(dir + "/out.data").substr(test::read_file(dir + "/out.data").find('\n')));
  const System a = read_data_file(dir + "/out.data");
  EXPECT_EQ(a.n(), static_cast<int64_t>(lat.x.size()));
  EXPECT_EQ(a.m(), static_cast<int64_t>(lat.springs.size()));
  EXPECT_NE(a.v[0][a.n() - 1], 0.0);  // velocities are written
}

TEST(DataFile, ErrorsNameFileAndLine) {
  const std::string dir = test::scratch_dir("io_errors");
  const std::string path = dir + "/bad.data";
  test::write_file(path, "t\n\n2 atoms\n1 bonds\n1 atom types\n1 bond types\n\n0 30 xlo xhi\n0 10 ylo yhi\n"
                         "-1 1 zlo zhi\n\nMasses\n\n1 1\n\nAtoms # bond\n\n1 1 1 0 0 0\n2 1 1 1 0 0\n\n"
                         "Bonds\n\n1 1 1 3\n");
  try {
    read_data_file(path);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ":23: bond to missing atom id 3") << e.what();
    EXPECT_EQ(e.code(), kExitInput);
  }
}

TEST(Tokens, NumbersParseAsStrtodDidAndEverythingElseIsRefused) {
  // The readers parse with std::from_chars (no copy per token); these are strtod's results.
  const Where at{"f.data", 7};
  for (const char* tok : {"1.5", "+1.5", "-0.25", "1e-3", "1E+3", "3", "0.1", "2.2250738585072014e-308",
                          "4.9406564584124654e-324", "123456789.123456789"})
    EXPECT_EQ(parse_real(tok, at, "x"), std::strtod(tok, nullptr)) << tok;
  EXPECT_EQ(parse_int("+42", at, "id"), 42);
  EXPECT_EQ(parse_int("-7", at, "id"), -7);
  const auto message = [&](auto parse, const char* tok) {
    try {
      parse(tok);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const auto real_of = [&](const char* t) { return parse_real(t, at, "mass"); };
  const auto int_of = [&](const char* t) { return parse_int(t, at, "atom id"); };
  EXPECT_EQ(message(real_of, "1.5x"), "f.data:7: mass '1.5x' is not a number");
  EXPECT_EQ(message(real_of, "0x10"), "f.data:7: mass '0x10' is not a number");
  EXPECT_EQ(message(real_of, "++1"), "f.data:7: mass '++1' is not a number");
  EXPECT_EQ(message(real_of, "+"), "f.data:7: mass '+' is not a number");
  EXPECT_EQ(message(real_of, "inf"), "f.data:7: mass 'inf' is not a finite number");
  EXPECT_EQ(message(real_of, "nan"), "f.data:7: mass 'nan' is not a finite number");
  EXPECT_EQ(message(real_of, "1e999"), "f.data:7: mass '1e999' is not a finite number");
  EXPECT_EQ(message(int_of, "5.0"), "f.data:7: atom id '5.0' is not an integer");
  EXPECT_EQ(message(int_of, "99999999999999999999"), "f.data:7: atom id '99999999999999999999' is out of range");
}

TEST(CreateBonds, FindsExactlyTheLatticeNeighbours) {
  // A compact lattice, and a long bar whose two clamps (a few particles each, 2000 spacings
  // apart) span a box of mostly empty cells: the sparse cell list handles both.
  for (const auto& [nx, ny] : {std::pair{30, 20}, std::pair{2000, 4}}) {
    const std::string dir = test::scratch_dir("io_create_bonds");
    auto lat = test::triangular_lattice(nx, ny, 1, 2);
    const size_t topology = lat.springs.size();
    lat.springs.clear();
    test::write_lattice(lat, dir + "/lat.data", 3, 1);
    System sys = read_data_file(dir + "/lat.data");
    EXPECT_EQ(create_bonds(sys, 2, 3, 1, 0.9, 1.1), 0) << nx;
    for (int ti = 1; ti <= 3; ++ti)
      for (int tj = ti; tj <= 3; ++tj) create_bonds(sys, ti, tj, 1, 0.9, 1.1);
    EXPECT_EQ(sys.m(), static_cast<int64_t>(topology)) << nx;
    // A second pass adds nothing: existing pairs are skipped.
    create_bonds(sys, 1, 1, 1, 0.9, 1.1);
    EXPECT_EQ(sys.m(), static_cast<int64_t>(topology)) << nx;
    // Also with the types the other way round, and under another spring type.
    EXPECT_EQ(create_bonds(sys, 3, 1, 2, 0.9, 1.1), 0) << nx;
    EXPECT_EQ(sys.m(), static_cast<int64_t>(topology)) << nx;
  }
}

TEST(CreateBonds, SparseCellListFindsThePairsAtBothEndsOfALongBar) {
  // Both clamps of one type: its candidates span a 2000-spacing box of mostly empty cells, so the
  // cells are looked up by binary search; the springs found are the lattice's within each clamp.
  const std::string dir = test::scratch_dir("io_create_bonds_sparse");
  auto lat = test::triangular_lattice(2000, 4, 1, 2);
  for (int& t : lat.type)
    if (t == 3) t = 2;
  int64_t expected = 0;
  for (const auto& [a, b] : lat.springs) expected += lat.type[a] == 2 && lat.type[b] == 2;
  lat.springs.clear();
  test::write_lattice(lat, dir + "/lat.data", 3, 1);
  System sys = read_data_file(dir + "/lat.data");
  EXPECT_EQ(create_bonds(sys, 2, 2, 1, 0.9, 1.1), expected);
  EXPECT_GT(expected, 0);
}

TEST(Dump, LammpsTextFormatSortedById) {
  const std::string dir = test::scratch_dir("io_dump");
  test::write_lattice(test::triangular_lattice(4, 3, 1, 1), dir + "/lat.data");
  test::run_script("read_data " + dir + "/lat.data\nbond 1 leb 1 1 2\ndump " + dir + "/d.%d 5 id x y sxx\nrun 0.1 5\n");
  const std::string text = test::read_file(dir + "/d.5");
  EXPECT_EQ(text.rfind("ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n12\nITEM: BOX BOUNDS ss ss pp\n", 0), 0u) << text;
  const size_t rows = text.find("ITEM: ATOMS id x y sxx\n");
  ASSERT_NE(rows, std::string::npos) << text;
  std::istringstream in(text.substr(rows + 23));
  std::string line;
  for (int64_t id = 1; std::getline(in, line); ++id) {
    std::istringstream ls(line);
    int64_t got;
    double x, y, sxx;
    ASSERT_TRUE(ls >> got >> x >> y >> sxx) << line;
    EXPECT_EQ(got, id);
  }
  EXPECT_TRUE(std::filesystem::exists(dir + "/d.0"));
}

namespace {
const std::string kAllDumpColumns = "id type x y z vx vy vz sxx syy szz sxy sxz syz";

// Every column of a dump of kAllDumpColumns reads back to the run's own state, bit for bit
// (shortest round-trip decimals), in 2D (z from the data file, vz 0) and in 3D; the stress
// columns parse.
void expect_dump_holds_the_state(const Session& s, const std::string& path) {
  const std::string text = test::read_file(path);
  const std::string header = "ITEM: ATOMS " + kAllDumpColumns + "\n";
  const size_t rows = text.find(header);
  ASSERT_NE(rows, std::string::npos) << path;
  std::map<int64_t, int64_t> index;  // id -> the particle's index in the session
  for (int64_t i = 0; i < s.sys.n(); ++i) index[s.sys.id[i]] = i;
  std::istringstream in(text.substr(rows + header.size()));
  std::string line;
  int64_t count = 0, last = 0;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    int64_t id = 0;
    int32_t type = 0;
    double x[3], v[3], stress[6];
    ASSERT_TRUE(ls >> id >> type >> x[0] >> x[1] >> x[2] >> v[0] >> v[1] >> v[2]) << line;
    for (double& c : stress) ASSERT_TRUE(ls >> c) << line;
    EXPECT_GT(id, last);
    last = id;
    const int64_t i = index.at(id);
    EXPECT_EQ(type, s.sys.type[i]);
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(x[c], s.sys.x[c][i]) << "id " << id << " x" << c;
      EXPECT_EQ(v[c], c < s.sys.dim ? s.sys.v[c][i] : 0.0) << "id " << id << " v" << c;
    }
    ++count;
  }
  EXPECT_EQ(count, s.sys.n());
}
}  // namespace

TEST(Dump, EveryColumnReadsBackToTheRunsStateExactly) {
  const std::string dir = test::scratch_dir("io_dump_columns");
  const std::string columns = " " + kAllDumpColumns + "\n";
  test::write_lattice(test::triangular_lattice(12, 8, 1, 2), dir + "/lat.data");
  const Session flat = test::run_script("read_data " + dir + "/lat.data\nbond 1 leb 1 1 1.05\nfix 2 0 0 0\nfix 3 0.05 0 0\n"
                                        "dump " + dir + "/flat.%d 40" + columns + "run 0.1 40\n");
  ASSERT_EQ(flat.sys.dim, 2);
  expect_dump_holds_the_state(flat, dir + "/flat.40");
  test::write_cubic_block(dir + "/cube.data", 6, 4, 3, 0.01);
  const Session cube = test::run_script("read_data " + dir + "/cube.data\ncreate_bonds 1 1 1 0.9 1.1\n"
                                        "create_bonds 1 2 1 0.9 1.1\ncreate_bonds 1 3 1 0.9 1.1\nbond 1 leb 1 1 1.04\n"
                                        "fix 2 0 0 0\nfix 3 0.02 0 0\ndump " + dir + "/cube.%d 40" + columns + "run 0.1 40\n");
  ASSERT_EQ(cube.sys.dim, 3);
  expect_dump_holds_the_state(cube, dir + "/cube.40");
}

TEST(Dump, WrittenInTheBackgroundInStepOrder) {
  // Dumps are formatted by writer threads while the run goes on (app/dump_pipeline.hpp). A
  // pattern without %d is rewritten at every dump step: it must end holding the last step, and
  // the per-step files must match those of runs with one dump in flight at a time.
  const std::string dir = test::scratch_dir("io_dump_async");
  test::write_lattice(test::triangular_lattice(30, 20, 1, 2), dir + "/lat.data");
  const std::string setup = "read_data " + dir + "/lat.data\nbond 1 leb 1 1 1.05\nfix 2 0 0 0\nfix 3 0.05 0 0\n";
  test::run_script(setup + "dump " + dir + "/last 1 id x y vx\ndump " + dir + "/d.%d 1 id x y vx\nrun 0.1 60\n");
  EXPECT_EQ(test::read_file(dir + "/last"), test::read_file(dir + "/d.60"));
  for (const int step : {7, 33}) {
    const std::string one = dir + "/one" + std::to_string(step);
    const std::string n = std::to_string(step);
    test::run_script(setup + "dump " + one + ".dump " + n + " id x y vx\nrun 0.1 " + n + "\n");
    EXPECT_EQ(test::read_file(one + ".dump"), test::read_file(dir + "/d." + std::to_string(step))) << step;
  }
  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

TEST(Dump, AFailedBackgroundWriteStopsTheRunWithThePath) {
  const std::string dir = test::scratch_dir("io_dump_fail");
  test::write_lattice(test::triangular_lattice(6, 4, 1, 1), dir + "/lat.data");
  try {
    test::run_script("read_data " + dir + "/lat.data\nbond 1 leb 1 1 2\ndump " + dir +
                     "/missing/d.%d 5 id x y\nrun 0.1 50\n");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), kExitIo);
    EXPECT_NE(std::string(e.what()).find(dir + "/missing/d.0"), std::string::npos) << e.what();
  }
}
