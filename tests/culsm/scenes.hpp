// Scenes shared by the determinism and GPU tests: a clamped triangular lattice pulled to fracture.
#pragma once

#include <string>

namespace culsm::test {

// Writes DIR/lat.data (nx x ny lattice, clamp columns of types 2 and 3) and returns the script
// lines that load it with spring law SPRING ("leb 1 1 1.05" breaks within a few hundred steps),
// pull the right clamp at speed V and write thermo and dumps (with stress) into OUT.
std::string pulled_lattice(const std::string& dir, const std::string& out, int nx, int ny, const std::string& spring,
                           double v);

}  // namespace culsm::test
