// LAMMPS data files (atom_style bond or atomic) in and out.
#pragma once

#include <string>

#include "model/system.hpp"

namespace culsm {

// Reads FILE into a fresh System (particles sorted by id, springs in file order with parameters
// still unset). Throws InputError "FILE:LINE: message" for anything malformed or impossible, and
// ResourceError for a scene too large for host memory; both from the header counts, before the
// sections are read.
System read_data_file(const std::string& path);

// Writes the current state as atom_style bond (Masses, Atoms, Velocities, Bonds of every spring
// not broken for good, those of types without a `bond` definition included), atomically
// (temporary file, then rename).
void write_data_file(const System& sys, const std::string& path, const std::string& title);

}  // namespace culsm
