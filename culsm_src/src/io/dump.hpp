// LAMMPS text dumps (readable by OVITO, ASE and LAMMPS read_dump).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "model/system.hpp"

namespace culsm {

enum class DumpColumn { id, type, x, y, z, vx, vy, vz, sxx, syy, szz, sxy, sxz, syz };

struct DumpSpec {
  std::string pattern;  // "%d" becomes the step
  int64_t every = 0;
  std::vector<DumpColumn> columns;
  bool needs_stress() const;
};

// Parses a column name; returns false when unknown.
bool parse_dump_column(const std::string& name, DumpColumn& out);
std::string dump_path(const std::string& pattern, int64_t step);

// Writes one snapshot atomically. `stress` is used only when the spec asks for stress columns.
void write_dump(const DumpSpec& spec, const System& sys, const std::array<std::vector<real>, 6>& stress);

}  // namespace culsm
