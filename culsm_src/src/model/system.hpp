// The simulation state on the host: particles, springs and per-type tables, in structure-of-arrays
// form. Backends copy it in, advance it, and copy it back; the physics lives in physics/.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "physics/precision.hpp"
#include "physics/spring_law.hpp"

namespace culsm {

struct Box {
  std::array<real, 3> lo{0, 0, 0};
  std::array<real, 3> hi{0, 0, 0};
};

// Per-type tables are written to checkpoints byte for byte (io/restart.cpp), so they have no
// implicit padding: `reserved` fills the holes with zeros, and a checkpoint's bytes depend only
// on the state (uninitialised padding made two equal runs write different files).

// Per particle type: mass and the optional prescribed motion of `fix TYPE VX VY VZ`.
struct ParticleType {
  real mass = 0;
  bool mass_set = false;
  std::array<bool, 3> fixed{false, false, false};
  std::array<uint8_t, 4> reserved{};
  std::array<real, 3> v_fixed{0, 0, 0};
  bool is_fixed() const { return fixed[0] || fixed[1] || fixed[2]; }
};
static_assert(sizeof(ParticleType) == 8 + 1 + 3 + 4 + 24, "ParticleType must have no padding");

// Per spring type, as given by a `bond` command.
struct SpringType {
  bool defined = false;
  std::array<uint8_t, 3> reserved{};
  SpringStyle style = SpringStyle::leb;
  real k = 0, r0 = 0, rc = 0;  // leb, cut
  real eps_c = 0;              // lecs (R0 is each spring's initial length)
};
static_assert(sizeof(SpringType) == 1 + 3 + 4 + 32, "SpringType must have no padding");

// Quasi-static increments since the previous thermo row (io/thermo.hpp). Part of the state, so a
// run resumed at a row's step writes that row again with the same numbers.
struct QuasiStaticTally {
  int64_t iterations = 0;  // FIRE iterations
  int64_t breaks = 0;      // springs broken
  real fmax = 0;           // largest free-particle force after the last relaxation
  int32_t converged = 1;   // 1: every relaxation stopped by FTOL or ETOL
  int32_t reported = 0;    // 1: a row has shown these; the next increment starts a new tally
};
static_assert(sizeof(QuasiStaticTally) == 32, "QuasiStaticTally must have no padding");

struct System {
  int dim = 2;
  Box box;
  // Particles, sorted by id. All three coordinates live on the host (z of a 2D scene is kept for
  // output); backends of a 2D scene copy and advance only x and y.
  std::vector<int64_t> id;
  std::vector<int32_t> type;  // 1-based particle type
  std::array<std::vector<real>, 3> x, v, f;  // f: last total force (spring + damping)
  bool forces_valid = false;  // f matches x, v and the spring states (set by backends)

  // Springs. Ends are particle indices (not ids). Parameters are per spring so lecs springs (own
  // R0) need no special case in the hot loops; cutoff_code packs RC and the state (spring_law.hpp).
  std::vector<int32_t> si, sj, stype;
  std::vector<real> k, r0, cutoff_code;

  std::vector<ParticleType> ptypes;  // index = particle type, 0 unused
  std::vector<SpringType> stypes;    // index = spring type, 0 unused

  // Run bookkeeping, saved in every checkpoint. Time is time_origin + (step - step_origin) dt,
  // with the origin reset only when dt changes, so it does not depend on how a run was split.
  int64_t step = 0;
  int64_t step_origin = 0;
  real time_origin = 0;
  real dt = 0;  // of the last run
  real damping = 0;
  // Per particle type with a `fix`: one anchor particle and its position when the fix was set;
  // the rigid displacement reported by thermo is the anchor's displacement since then.
  std::vector<int64_t> fix_anchor;               // -1 when the type is not fixed
  std::vector<std::array<real, 3>> fix_origin;
  // `halt failure`: largest reaction seen so far in this scene.
  real halt_peak = 0;
  // Quasi-static loading's secant predictor (app/quasistatic.cpp): the positions before the last
  // load increment (equal to x after an increment that broke springs); empty when there is none.
  // Commands that change the loading or the model clear it.
  std::array<std::vector<real>, 3> x_prev;
  // What the thermo row of a quasistatic run adds: the increments since the previous row.
  QuasiStaticTally qs_tally;

  real time() const { return time_origin + static_cast<real>(step - step_origin) * dt; }

  int64_t n() const { return static_cast<int64_t>(id.size()); }
  int64_t m() const { return static_cast<int64_t>(si.size()); }
  int ntypes() const { return static_cast<int>(ptypes.size()) - 1; }
  int nspring_types() const { return static_cast<int>(stypes.size()) - 1; }
};

}  // namespace culsm
