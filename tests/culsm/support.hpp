// Test helpers: scenes written to a scratch folder and run through the real script interpreter.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "app/session.hpp"
#include "io/errors.hpp"

namespace culsm::test {

// A fresh scratch folder per test, removed at the end of the test binary.
std::string scratch_dir(const std::string& name);
void write_file(const std::string& path, const std::string& text);
std::string read_file(const std::string& path);

// Runs a script (lines separated by '\n') in-process; returns the finished session.
Session run_script(const std::string& text, BackendChoice backend = BackendChoice::cpu, int threads = 1,
                   StepChoice step = StepChoice::automatic, Precision precision = Precision::float64,
                   int lanes = 0);

// The message of the culsm::Error that fn() throws ("" when it throws none), and its exit code
// into *code.
template <typename Fn>
std::string error_of(Fn&& fn, int* code = nullptr) {
  try {
    fn();
  } catch (const Error& e) {
    if (code) *code = e.code();
    return e.what();
  }
  return "";
}

// A CSV with a leading '#' line: column name -> values.
std::map<std::string, std::vector<double>> read_thermo(const std::string& path);

// A triangular lattice (spacing a, nx by ny, rows alternately shifted by a/2), all springs of type
// 1 between nearest neighbours. Particles in the first/last `clamp` columns get types 2 and 3.
struct Lattice {
  std::vector<double> x, y;
  std::vector<int> type;
  std::vector<std::pair<int, int>> springs;  // 0-based ends
};
Lattice triangular_lattice(int nx, int ny, double a, int clamp);
void write_lattice(const Lattice& lat, const std::string& path, int ntypes = 3, int nspring_types = 1);

}  // namespace culsm::test
