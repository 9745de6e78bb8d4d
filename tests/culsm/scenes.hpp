// Scenes shared by the determinism, mixed-precision and GPU tests: a clamped triangular lattice
// pulled to fracture, and a clamped simple cubic block.
#pragma once

#include <string>

namespace culsm::test {

// Writes DIR/lat.data (nx x ny lattice, clamp columns of types 2 and 3) and returns the script
// lines that load it with spring law SPRING ("leb 1 1 1.05" breaks within a few hundred steps),
// pull the right clamp at speed V and write thermo and dumps (with stress) into OUT.
std::string pulled_lattice(const std::string& dir, const std::string& out, int nx, int ny, const std::string& spring,
                           double v);

// Writes PATH: an nx x ny x nz simple cubic block of unit spacing (atom style atomic, no bonds),
// the x = 0 face of type 2, the x = nx - 1 face of type 3, the rest type 1; particle k (from 1)
// moved by jitter * ((7 k) mod 5) along x, so the block is not stress free at rest.
void write_cubic_block(const std::string& path, int nx, int ny, int nz, double jitter = 0);

}  // namespace culsm::test
