// `create_bonds`: springs between all particle pairs of two types within a distance window.
#pragma once

#include "model/system.hpp"

namespace culsm {

// Appends springs of type `spring_type` between particles of types ti and tj (unordered) with
// rmin <= r <= rmax, skipping pairs already joined by a spring. A uniform cell list of edge rmax
// makes it O(N). New springs are appended in increasing (i, j) index order, so the result does not
// depend on anything but the input. Returns the number of springs added.
int64_t create_bonds(System& sys, int ti, int tj, int spring_type, real rmin, real rmax);

}  // namespace culsm
