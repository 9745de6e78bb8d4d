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

// The state one dump reads. Positions and velocities are a copy taken at `step` (component-major:
// x for each of the D dimensions, then v, n values each), so the run may go on while the dump is
// written; ids, types, the box and the z of a 2D scene do not change during a run and are read
// from the System.
struct DumpFrame {
  int64_t step = 0;
  const System* sys = nullptr;
  const real* motion = nullptr;
  const std::array<std::vector<real>, 6>* stress = nullptr;  // only for specs with stress columns

  // Component c of the positions or velocities, one value per particle; nullptr for the
  // velocities' z of a 2D scene, which is 0.
  const real* x_of(int c) const { return c < sys->dim ? motion + c * sys->n() : sys->x[c].data(); }
  const real* v_of(int c) const { return c < sys->dim ? motion + (sys->dim + c) * sys->n() : nullptr; }
};

class AtomicFile;
// Writes one snapshot into `out`; the caller commits it (app/dump_pipeline.cpp).
void format_dump(const DumpSpec& spec, const DumpFrame& frame, AtomicFile& out);

}  // namespace culsm
