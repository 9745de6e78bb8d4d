// Exact binary checkpoints: every bit of the state that the next step depends on, so a run resumed
// from a checkpoint is bitwise identical to the uninterrupted run. Native byte order and doubles;
// the header records the format version and is checked on reading.
#pragma once

#include <string>

#include "model/system.hpp"

namespace culsm {

void write_restart(const System& sys, const std::string& path);
System read_restart(const std::string& path);

}  // namespace culsm
