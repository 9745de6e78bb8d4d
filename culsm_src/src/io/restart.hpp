// Exact binary checkpoints: every bit of the state that the next step depends on, so a run resumed
// from a checkpoint is bitwise identical to the uninterrupted run, and the thermo CSV written up to
// it, so the resumed run's CSV is the uninterrupted run's too. Native byte order and doubles; the
// header records the format version and is checked on reading.
#pragma once

#include <string>

#include "model/system.hpp"

namespace culsm {

struct Checkpoint {
  System sys;
  std::string thermo_csv;  // the CSV as it stood at the checkpoint; empty when none was written
};

void write_restart(const System& sys, const std::string& thermo_csv, const std::string& path);
// Refuses (ResourceError) a checkpoint whose scene does not fit in host memory before reading it.
Checkpoint read_restart(const std::string& path);

}  // namespace culsm
