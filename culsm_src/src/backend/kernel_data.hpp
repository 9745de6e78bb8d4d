// The data layout the step kernels see, and the per-element bodies of every kernel, written once
// for the CPU loops (backend/cpu_backend.cpp) and the CUDA kernels (backend/cuda/).
//
// One step, after an initial half kick (initial_body):
//   spring pass   (spring_body, one spring each):   force factor and breaking rule, spring force
//                                                   vector stored per spring (one square root
//                                                   per spring, not per end)
//   particle pass (particle_body, one particle each): gather the particle's spring forces in slot
//                                                   order, damping, final half kick, and unless
//                                                   the step ends a batch the next step's initial
//                                                   half kick and drift. The particle pass reads
//                                                   no neighbour positions, so it may move
//                                                   particles in place.
// Bytes moved per step (float64, D dimensions, W slots, m springs, n particles):
//   spring pass   m (4 + 4 + 8 + 8 + 8) + m 2 * 8 D (end positions, mostly cache hits) + m 8 D (store)
//   particle pass n (8 D x + 8 D v) * 2 + n W (4 + 8 D) + n 4 (type)
//
// The fused step (fused_particle_body) does both passes in one: each particle evaluates its own
// springs from its neighbours' positions (each spring is computed at both ends, which get
// bitwise opposite forces because x_j - x_i = -(x_i - x_j) exactly) and writes the drifted
// position into a second buffer, since its neighbours still read the current one. It gives the
// same bits as the two-pass step and moves
//   n (8 D x read + 8 D x' write + 16 D v + 4 type) + n W 4 (slot word: neighbour, type, flag)
// (plus neighbour positions, mostly cache hits): 92 B per particle-step in 2D with W = 6, against
// ~330. Mixed precision (xr, u, un, vm below) stores 4-byte positions and velocities:
//   n (4 D xr + 4 D u read + 4 D u' write + 8 D v32 + 4 type) + n W 4: 68 B in 2D with W = 6.
// The CUDA backend runs it by default where every spring of a type shares K, R0 and RC
// (SlotModel); `--step` chooses.
#pragma once

#include <cmath>
#include <cstdint>
#include <type_traits>

#include "physics/fire.hpp"
#include "physics/integrator.hpp"
#include "physics/precision.hpp"
#include "physics/spring_law.hpp"
#include "physics/virial.hpp"

namespace culsm {

// Slot word (SlotModel), one int32 per adjacency slot of the fused step: the spring's parameter
// set in bits 0-6, the broken flag in bit 7, and the neighbour as the signed index offset j - i in
// bits 8-31, so a slot costs 4 bytes of the step's traffic instead of 8 for a separate index.
constexpr int kSlotTypeBits = 7;
constexpr int32_t kSlotTypeMask = (int32_t(1) << kSlotTypeBits) - 1;
constexpr int32_t kSlotBroken = int32_t(1) << kSlotTypeBits;
constexpr int kSlotOffsetShift = kSlotTypeBits + 1;
constexpr int64_t kSlotMaxOffset = (int64_t(1) << (31 - kSlotOffsetShift)) - 1;

// Shifted through uint32 because left-shifting a negative int is undefined before C++20.
CULSM_HD int32_t slot_word(int64_t offset, int32_t spring_type, bool broken) {
  return static_cast<int32_t>(static_cast<uint32_t>(offset) << kSlotOffsetShift) | spring_type |
         (broken ? kSlotBroken : 0);
}
// The neighbour of particle i in the slot (arithmetic right shift keeps the offset's sign).
CULSM_HD int64_t slot_neighbour(int64_t i, int32_t word) { return i + (word >> kSlotOffsetShift); }

// A parameter set of the fused step (the spring's K, R0 and cutoff code), packed and aligned so
// a slot's parameters arrive in two 16-byte loads from one address.
struct alignas(32) SlotParams {
  real k, r0, code, unused;  // trivial: a __shared__ table of them needs no constructor
};

// Particle index of the fused step's bodies: 32-bit on the GPU, where n < 2^31
// (io/data_file.cpp) lets it form an address in one multiply-add instead of 64-bit adds and
// shifts; 64-bit on the CPU, where a 32-bit index costs a sign extension per load. The bodies'
// signatures thus differ between nvcc's host and device passes, which is sound because each pass
// only calls them from its own code: no __global__ signature uses it.
#if defined(__CUDA_ARCH__)
using BodyIndex = int32_t;
#else
using BodyIndex = int64_t;
#endif

// Adjacency widths of the lattices we generate get a compiled slot count (square 4, triangular
// 6, simple cubic 6, FCC 12): fn(std::integral_constant<int, W>{}) with W = width for those,
// W = 0 (the generic loop, width read at run time) for anything else.
template <typename Fn>
void with_width(int width, Fn&& fn) {
  switch (width) {
    case 4: fn(std::integral_constant<int, 4>{}); break;
    case 6: fn(std::integral_constant<int, 6>{}); break;
    case 8: fn(std::integral_constant<int, 8>{}); break;
    case 12: fn(std::integral_constant<int, 12>{}); break;
    default: fn(std::integral_constant<int, 0>{}); break;
  }
}

template <int D>
struct KernelData {
  static constexpr int dim = D;
  int64_t n = 0;  // particles
  int64_t m = 0;  // springs (arrays hold m + 1: index m is the zero-force padding spring)
  int width = 0;  // adjacency slots per particle
  real* x[D] = {};
  real* v[D] = {};
  real* f[D] = {};  // total force of the last evaluation
  const int32_t* type = nullptr;
  // Per particle type (index 0 unused).
  const real* mass = nullptr;
  const real* half_dt_over_m = nullptr;
  const int32_t* fixed_mask = nullptr;  // bit c: component c prescribed (int32: gatherable)
  const real* v_fixed = nullptr;        // 3 per type
  // Springs.
  const int32_t* si = nullptr;
  const int32_t* sj = nullptr;
  const real* k = nullptr;
  const real* r0 = nullptr;
  real* code = nullptr;     // cutoff code (spring_law.hpp)
  real* fs[D] = {};         // spring force on its first end
  const int32_t* entry = nullptr;  // adjacency, slot-major (model/topology.hpp)
  // Fused step only (SlotModel): per slot its word (slot_word), per parameter set K, R0 and
  // cutoff code (SlotParams), and the buffer the drifted positions go to.
  int32_t* word = nullptr;
  const SlotParams* slot_params = nullptr;
  const int32_t* first_slot = nullptr;
  real* xn[D] = {};
  // Mixed precision (--precision mixed, fused step only): inside a batch a position is xr + u, a
  // float32 reference plus a float32 displacement that also carries the reference's rounding
  // (fold_in_body), so their sum is the float64 position to ~1e-7 of |u|, not of |x|; velocities
  // are float32; all arithmetic stays float64. u ping-pongs with un as x with xn.
  float* xr[D] = {};
  float* u[D] = {};
  float* un[D] = {};
  float* vm[D] = {};
  int64_t drift = 0;  // mixed: drifts of the batch before this step's (fold_out_body)
  real* xprev[D] = {};  // quasi-static: positions before the last load increment (increment_body)
  real dt = 0;
  real damping = 0;
  real runaway_v2 = INFINITY;  // squared speed that flags a blow-up (FlatModel::runaway_v2)
};

// Spring pass body: force of spring s and the breaking rule.
template <int D>
CULSM_HD void spring_body(const KernelData<D>& p, int64_t s) {
  const int32_t i = p.si[s], j = p.sj[s];
  real d[D];
  real r2 = 0;
  CULSM_UNROLL
  for (int c = 0; c < D; ++c) {
    d[c] = p.x[c][j] - p.x[c][i];
    r2 += d[c] * d[c];
  }
  const real code = p.code[s];
  const real fac = spring_force_factor(p.k[s], p.r0[s], code, r2);
  const real next = next_cutoff_code(code, r2);
  if (next != code) p.code[s] = next;  // springs break rarely: no store traffic otherwise
  CULSM_UNROLL
  for (int c = 0; c < D; ++c) p.fs[c][s] = fac * d[c];
}

// Sum of the spring forces on particle i, in its fixed slot order. W > 0 fixes the adjacency
// width at compile time (the slot loop unrolls and the CPU loop over particles vectorises); W = 0
// reads it from p.width.
template <int D, int W>
CULSM_HD void gather_spring_force(const KernelData<D>& p, int64_t i, real out[D]) {
  CULSM_UNROLL
  for (int c = 0; c < D; ++c) out[c] = 0;
  const int width = W > 0 ? W : p.width;
  CULSM_UNROLL
  for (int slot = 0; slot < width; ++slot) {
    const int32_t e = p.entry[slot * p.n + i];
    const int32_t s = e >> 1;
    const real sign = (e & 1) ? real(-1) : real(1);
    CULSM_UNROLL
    for (int c = 0; c < D; ++c) out[c] += sign * p.fs[c][s];
  }
}

enum class StepEnd { final_only, fused_next_initial };

// One component of the rest of a step once the spring force is known: damping, the final half
// kick and, for fused_next_initial, the next initial half kick and drift of x (identical
// arithmetic to running them as separate passes, so batching never changes bits). Returns the
// total force, which a step that ends a batch keeps. Every particle update of every backend is this.
template <StepEnd End>
CULSM_HD real finish_component(real& x, real& v, real force, real damping, real h, real dt, bool fixed, real vfix) {
  const real fc = force + damping_force(damping, v);
  final_integrate(v, fc, h, fixed, vfix);
  if constexpr (End == StepEnd::fused_next_initial) initial_integrate(x, v, fc, h, dt, fixed, vfix);
  return fc;
}

// Particle pass body once particle i's spring force is known: finish_component per component,
// the drifted position into `xout` (p.x in place for the two-pass step, p.xn for the fused one).
template <int D, StepEnd End, bool Mixed = false>
CULSM_HD void finish_particle(const KernelData<D>& p, BodyIndex i, const real force[D], real* const* xout) {
  constexpr bool drifts = End == StepEnd::fused_next_initial;
  const int32_t t = p.type[i];
  const real h = p.half_dt_over_m[t];
  const int32_t mask = p.fixed_mask[t];
  CULSM_UNROLL
  for (int c = 0; c < D; ++c) {
    real vc = Mixed ? real(p.vm[c][i]) : p.v[c][i];
    real xc = !drifts ? real(0) : Mixed ? real(p.u[c][i]) : p.x[c][i];  // x += dt v moves u alike
    const bool fixed = (mask >> c) & 1u;
    const real vfix = p.v_fixed[3 * t + c];
    const real fc = finish_component<End>(xc, vc, force[c], p.damping, h, p.dt, fixed, vfix);
    if constexpr (drifts) {
      if (Mixed && fixed)  // from the batch's first position, not accumulated (fold_out_body)
        xc = (p.x[c][i] - real(p.xr[c][i])) + real(p.drift + 1) * (p.dt * vfix);
      if constexpr (Mixed) p.un[c][i] = static_cast<float>(xc);
      else xout[c][i] = xc;
    } else {
      p.f[c][i] = fc;
    }
    if constexpr (Mixed) p.vm[c][i] = static_cast<float>(vc);
    else p.v[c][i] = vc;
  }
}

template <int D, int W, StepEnd End>
CULSM_HD void particle_body(const KernelData<D>& p, int64_t i) {
  real force[D];
  gather_spring_force<D, W>(p, i, force);
  finish_particle<D, End>(p, static_cast<BodyIndex>(i), force, p.x);
}

// Component c of x_j - x_i. Mixed: the float32 parts are exact in float64 and so are their
// differences, so the result is rounded once, as in float64.
template <int D, bool Mixed>
CULSM_HD real separation(const KernelData<D>& p, int c, int64_t j, real xi, real ui) {
  if constexpr (Mixed) return (real(p.xr[c][j]) - xi) + (real(p.u[c][j]) - ui);
  else return p.x[c][j] - xi;
}

// One slot's spring at separation d (word w, parameter sets in `table`): the force factor, with
// F = factor * d, and in `breaks` whether it breaks in this evaluation (the other end decides
// the same from the same r2).
template <int D>
CULSM_HD real slot_factor(int32_t w, const real d[D], const SlotParams* table, bool& breaks) {
  const SlotParams sp = table[w & kSlotTypeMask];
  const real code = (w & kSlotBroken) ? real(0) : sp.code;
  real r2 = 0;
  CULSM_UNROLL
  for (int c = 0; c < D; ++c) r2 += d[c] * d[c];
  breaks = next_cutoff_code(code, r2) != code;
  return spring_force_factor(sp.k, sp.r0, code, r2);
}

// The spring force on a particle from its W slots, summed in slot order (the rounding every
// backend and step shares): the slots' words w, the separations d to the neighbours, the
// parameter sets in `table`. Returns the slots whose spring breaks in this evaluation, one bit each.
template <int D, int W>
CULSM_HD uint32_t sum_slot_forces(const int32_t w[W], const real d[W][D], const SlotParams* table, real out[D]) {
  uint32_t breaks = 0;
  CULSM_UNROLL
  for (int slot = 0; slot < W; ++slot) {
    // The parameters are loaded here, not with the positions: 6 slots' parameters held across
    // the loop cost ~26 more registers per thread, which the fused kernel pays in occupancy.
    bool broken = false;
    const real fac = slot_factor<D>(w[slot], d[slot], table, broken);
    if (broken) breaks |= 1u << slot;
    CULSM_UNROLL
    for (int c = 0; c < D; ++c) out[c] += fac * d[slot][c];
  }
  return breaks;
}

// Fused step: particle i evaluates its springs (force and breaking rule) from the current
// positions p.x, in the same slot order as gather_slot_force, so the sums are the same bits.
// With the width known (W > 0) the slots' words and then the neighbours' positions are loaded
// before any arithmetic, and the broken flags are stored last: a loop that loads, computes and
// (rarely) stores slot by slot waits for each slot's loads in turn, since a store to p.word may
// alias the next slot's loads, and on a GPU that chain of latencies bounds the step.
template <int D, int W, bool Mixed = false>
CULSM_HD void gather_slot_force(const KernelData<D>& p, BodyIndex i, real out[D]) {
  CULSM_UNROLL
  for (int c = 0; c < D; ++c) out[c] = 0;
  real xi[D], ui[D];
  CULSM_UNROLL
  for (int c = 0; c < D; ++c) {
    xi[c] = Mixed ? real(p.xr[c][i]) : p.x[c][i];
    ui[c] = Mixed ? real(p.u[c][i]) : real(0);
  }
  if constexpr (W > 0) {
    const BodyIndex n = static_cast<BodyIndex>(p.n);
    int32_t w[W];
    CULSM_UNROLL
    for (int slot = 0; slot < W; ++slot) w[slot] = p.word[slot * n + i];
    real d[W][D];
    CULSM_UNROLL
    for (int slot = 0; slot < W; ++slot) {
      const BodyIndex j = i + (w[slot] >> kSlotOffsetShift);  // slot_neighbour
      CULSM_UNROLL
      for (int c = 0; c < D; ++c) d[slot][c] = separation<D, Mixed>(p, c, j, xi[c], ui[c]);
    }
    const uint32_t breaks = sum_slot_forces<D, W>(w, d, p.slot_params, out);
    if (breaks != 0) {
      CULSM_UNROLL
      for (int slot = 0; slot < W; ++slot)
        if ((breaks >> slot) & 1u) p.word[slot * n + i] = w[slot] | kSlotBroken;
    }
  } else {
    for (int slot = 0; slot < p.width; ++slot) {
      const int64_t at = slot * p.n + i;
      const int32_t w = p.word[at];
      const int64_t j = slot_neighbour(i, w);
      real d[D];
      CULSM_UNROLL
      for (int c = 0; c < D; ++c) d[c] = separation<D, Mixed>(p, c, j, xi[c], ui[c]);
      bool broken = false;
      const real fac = slot_factor<D>(w, d, p.slot_params, broken);
      if (broken) p.word[at] = w | kSlotBroken;
      CULSM_UNROLL
      for (int c = 0; c < D; ++c) out[c] += fac * d[c];
    }
  }
}

template <int D, int W, StepEnd End, bool Mixed = false>
CULSM_HD void fused_particle_body(const KernelData<D>& p, BodyIndex i) {
  real force[D];
  gather_slot_force<D, W, Mixed>(p, i, force);
  finish_particle<D, End, Mixed>(p, i, force, p.xn);
}

// Longest mixed batch: the reference is re-taken at least this often (see fold_in_body).
constexpr int64_t kMixedMaxBatch = 1000;

// Mixed batches start and end in float64 (x, v, f), so everything outside a batch (observers,
// output, checkpoints, the next load) sees one representation. The reference is re-taken every
// batch, which keeps |u| to one batch's displacement (the backends cap the batch length).
template <int D>
CULSM_HD void fold_in_body(const KernelData<D>& p, int64_t i) {
  CULSM_UNROLL
  for (int c = 0; c < D; ++c) {
    const float xr = static_cast<float>(p.x[c][i]);
    p.xr[c][i] = xr;
    p.u[c][i] = static_cast<float>(p.x[c][i] - real(xr));  // the rounding, below 2^-24 |x|
    p.vm[c][i] = static_cast<float>(p.v[c][i]);
  }
}

// End of a mixed batch whose fused steps drifted `drifts` times. A prescribed component is
// replayed in float64 from x, which still holds its position at the batch's first drift: its
// float32 rounding, unlike a free particle's, is not pulled back by any spring and would add up
// batch after batch into the loading itself (measured: 4e-6 of the clamp displacement after
// 20k steps). So prescribed motion is bitwise the float64 step's at batch ends, and within a
// batch it is rounded once from that position (finish_particle) rather than accumulated.
template <int D>
CULSM_HD void fold_out_body(const KernelData<D>& p, int64_t i, int64_t drifts) {
  const int32_t t = p.type[i];
  const int32_t mask = p.fixed_mask[t];
  CULSM_UNROLL
  for (int c = 0; c < D; ++c) {
    if ((mask >> c) & 1u) {
      const real vfix = p.v_fixed[3 * t + c];
      real xc = p.x[c][i];
      for (int64_t k = 0; k < drifts; ++k) xc += p.dt * vfix;
      p.x[c][i] = xc;
      p.v[c][i] = vfix;
    } else {
      p.x[c][i] = real(p.xr[c][i]) + real(p.u[c][i]);
      p.v[c][i] = real(p.vm[c][i]);
    }
  }
}

// Total force (springs + damping) at the current state without moving anything (run setup).
template <int D>
CULSM_HD void store_total_force(const KernelData<D>& p, int64_t i, const real force[D]) {
  CULSM_UNROLL
  for (int c = 0; c < D; ++c) p.f[c][i] = force[c] + damping_force(p.damping, p.v[c][i]);
}

template <int D>
CULSM_HD void fused_force_body(const KernelData<D>& p, BodyIndex i) {
  real force[D];
  gather_slot_force<D, 0>(p, i, force);
  store_total_force(p, i, force);
}

template <int D>
CULSM_HD void force_body(const KernelData<D>& p, int64_t i) {
  real force[D];
  gather_spring_force<D, 0>(p, i, force);
  store_total_force(p, i, force);
}

// Per-spring cutoff codes from the slot flags, for the observers, checkpoints and output.
template <int D>
CULSM_HD void sync_code_body(const KernelData<D>& p, int64_t s) {
  if (p.word[p.first_slot[s]] & kSlotBroken) p.code[s] = real(0);
}


// Initial half kick and drift of the first step of a batch, from the stored forces.
template <int D>
CULSM_HD void initial_body(const KernelData<D>& p, int64_t i) {
  const int32_t t = p.type[i];
  const int32_t mask = p.fixed_mask[t];
  CULSM_UNROLL
  for (int c = 0; c < D; ++c) {
    real xc = p.x[c][i], vc = p.v[c][i];
    initial_integrate(xc, vc, p.f[c][i], p.half_dt_over_m[t], p.dt, (mask >> c) & 1u, p.v_fixed[3 * t + c]);
    p.x[c][i] = xc;
    p.v[c][i] = vc;
  }
}

template <typename T>
CULSM_HD void swap_pointers(T*& a, T*& b) {
  T* t = a;
  a = b;
  b = t;
}

// One fused batch (initial half step, nsteps - 1 fused steps, a final step) as one parallel
// region, written once for the backends that run it so: the CPU (OpenMP threads, a barrier
// between passes) and the CUDA persistent kernel (a cooperative grid, grid.sync()). The graph of
// the CUDA fused step launches the same passes as separate kernels. share(count, fn) calls fn(k)
// for the calling thread's k of [0, count); barrier() waits for every thread. A barrier stands
// wherever a pass reads what another thread wrote: neighbours' positions, and the slot flags
// that sync_code_body reads. Positions (mixed: displacements) ping-pong between the two buffers
// and are copied home when the batch ends on the other one; a mixed batch folds in at its start
// and out at its end (fold_in_body, fold_out_body).
template <int D, int W, bool Mixed, typename Share, typename Barrier>
CULSM_HD void fused_batch_body(KernelData<D> p, int64_t nsteps, const Share& share, const Barrier& barrier) {
  const KernelData<D> home = p;
  share(p.n, [&](int64_t i) {
    initial_body(p, i);
    if constexpr (Mixed) fold_in_body(p, i);  // particle i's own data: no barrier between
  });
  for (int64_t s = 0; s + 1 < nsteps; ++s) {
    barrier();
    p.drift = s;
    share(p.n, [&](int64_t i) {
      fused_particle_body<D, W, StepEnd::fused_next_initial, Mixed>(p, static_cast<BodyIndex>(i));
    });
    for (int c = 0; c < D; ++c) {
      if constexpr (Mixed) swap_pointers(p.u[c], p.un[c]);
      else swap_pointers(p.x[c], p.xn[c]);
    }
  }
  barrier();
  share(p.n, [&](int64_t i) { fused_particle_body<D, W, StepEnd::final_only, Mixed>(p, static_cast<BodyIndex>(i)); });
  barrier();
  // nsteps - 1 swaps: counted, not read off the pointers (nvcc 13 dropped a pointer comparison
  // here from the persistent kernel, so its batches ended a drift short; bench/RESULTS.md).
  const bool ends_away = !Mixed && (nsteps - 1) % 2 != 0;
  share(p.n, [&](int64_t i) {
    if constexpr (Mixed) {
      fold_out_body(p, i, nsteps - 1);
    } else if (ends_away) {
      for (int c = 0; c < D; ++c) home.x[c][i] = p.x[c][i];
    }
  });
  share(p.m, [&](int64_t s) { sync_code_body(home, s); });
}

// Squared length of spring s at the current positions.
template <int D>
CULSM_HD real spring_length2(const KernelData<D>& p, int64_t s) {
  const int32_t i = p.si[s], j = p.sj[s];
  real r2 = 0;
  CULSM_UNROLL
  for (int c = 0; c < D; ++c) {
    const real dc = p.x[c][j] - p.x[c][i];
    r2 += dc * dc;
  }
  return r2;
}

// Energy of spring s at the current state.
template <int D>
CULSM_HD real spring_energy_body(const KernelData<D>& p, int64_t s) {
  return spring_energy(p.k[s], p.r0[s], p.code[s], spring_length2(p, s));
}

// Whether spring s carries no force at the current positions (broken, or a cut spring beyond RC).
template <int D>
CULSM_HD bool broken_body(const KernelData<D>& p, int64_t s) {
  return !engaged(p.code[s], spring_length2(p, s));
}

template <int D>
CULSM_HD real kinetic_energy_body(const KernelData<D>& p, int64_t i) {
  real v2 = 0;
  CULSM_UNROLL
  for (int c = 0; c < D; ++c) v2 += p.v[c][i] * p.v[c][i];
  return real(0.5) * p.mass[p.type[i]] * v2;
}

// The spring of adjacency entry e at particle i: the separation d = x_j - x_i to its other end,
// and r^2.
template <int D>
CULSM_HD real slot_separation(const KernelData<D>& p, int64_t i, int32_t e, real d[D]) {
  const int32_t s = e >> 1;
  const int32_t j = (e & 1) ? p.si[s] : p.sj[s];
  real r2 = 0;
  CULSM_UNROLL
  for (int c = 0; c < D; ++c) {
    d[c] = p.x[c][j] - p.x[c][i];
    r2 += d[c] * d[c];
  }
  return r2;
}

// Spring force on particle i recomputed from positions (observers: reactions, stress).
template <int D>
CULSM_HD real slot_force(const KernelData<D>& p, int64_t i, int32_t e, real d[D]) {
  const int32_t s = e >> 1;
  const real r2 = slot_separation(p, i, e, d);
  return spring_force_factor(p.k[s], p.r0[s], p.code[s], r2);  // padding spring: code 0, no force
}

// Per-particle virial of LAMMPS compute stress/atom, Voigt order; 2D leaves zz, xz, yz at 0.
template <int D>
CULSM_HD void stress_body(const KernelData<D>& p, int64_t i, real out[6]) {
  const real mi = p.mass[p.type[i]];
  CULSM_UNROLL
  for (int q = 0; q < 6; ++q) {
    const int a = voigt_a(q), b = voigt_b(q);
    out[q] = (a < D && b < D) ? kinetic_stress_term(mi, p.v[a][i], p.v[b][i]) : real(0);
  }
  CULSM_UNROLL
  for (int slot = 0; slot < p.width; ++slot) {
    real d[D];
    const real fac = slot_force<D>(p, i, p.entry[slot * p.n + i], d);
    CULSM_UNROLL
    for (int q = 0; q < 6; ++q) {
      const int a = voigt_a(q), b = voigt_b(q);
      if (a < D && b < D) out[q] += spring_virial_term(fac, d[a], d[b]);
    }
  }
}

template <int D>
CULSM_HD bool finite_body(const KernelData<D>& p, int64_t i) {
  bool ok = true;
  real v2 = 0;
  CULSM_UNROLL
  for (int c = 0; c < D; ++c) {
    ok = ok && is_finite(p.x[c][i]) && is_finite(p.v[c][i]);
    v2 += p.v[c][i] * p.v[c][i];
  }
  return ok && v2 <= p.runaway_v2;  // also false for NaN
}

// ---- Minimisation (physics/fire.hpp): the passes of one FIRE iteration ----
//   relax_force_body  forces under the equilibrium law (engaged_at_rest) gathered per particle in
//                     slot order, prescribed components zeroed (their springs' pull is the
//                     reaction, observed separately), and the particle's terms of FireSums
//   fire_back_body    after an uphill step: half a step back (LAMMPS halfstepback), v = 0
//   fire_move_body    semi-implicit Euler kick, FIRE mixing, drift
// Each spring is evaluated at both ends from the same positions, so the two ends get bitwise
// opposite forces and every particle writes only its own data (no atomics, any thread count).
// The terms are reduced over blocks of kFireBlock particles by fire_tree, and the block partials
// again by fire_tree in groups of kFireBlock: the CUDA block tree's order, on both backends.

constexpr int kFireBlock = 256;

// A particle's (or a block's) share of FireSums: the sums add, the maxima take the larger.
CULSM_HD void fire_combine(FireSums& a, const FireSums& b) {
  a.vf += b.vf;
  a.vv += b.vv;
  a.ff += b.ff;
  a.energy += b.energy;
  a.vmax = fmax(a.vmax, b.vmax);
  a.fmax2 = fmax(a.fmax2, b.fmax2);
}

// The reduction tree over kFireBlock terms (t[k] += t[k + stride], stride = kFireBlock / 2 ... 1),
// as the CUDA backend's shared-memory tree runs it; t[0] holds the result.
inline void fire_tree(FireSums* t) {
  for (int stride = kFireBlock / 2; stride > 0; stride /= 2)
    for (int k = 0; k < stride; ++k) fire_combine(t[k], t[k + stride]);
}

// restart_dt > 0: the iteration restarts from v = 0, and vmax is that of v = restart_dt F / m
// (LAMMPS' velocity estimate for the move limit); otherwise that of the current velocities.
template <int D>
CULSM_HD FireSums relax_force_body(const KernelData<D>& p, int64_t i, real restart_dt) {
  real force[D];
  CULSM_UNROLL
  for (int c = 0; c < D; ++c) force[c] = 0;
  real energy = 0;
  for (int slot = 0; slot < p.width; ++slot) {
    const int32_t e = p.entry[slot * p.n + i];
    const int32_t s = e >> 1;
    real d[D];
    const real r2 = slot_separation(p, i, e, d);
    real es = 0;
    const real fac = rest_force_factor(p.k[s], p.r0[s], p.code[s], r2, es);
    energy += es;
    CULSM_UNROLL
    for (int c = 0; c < D; ++c) force[c] += fac * d[c];
  }
  const int32_t t = p.type[i];
  const int32_t mask = p.fixed_mask[t];
  const real dtfm = restart_dt / p.mass[t];
  FireSums out;
  out.energy = real(0.5) * energy;  // half of each spring at either end
  CULSM_UNROLL
  for (int c = 0; c < D; ++c) {
    const real fc = ((mask >> c) & 1) ? real(0) : force[c];
    const real vc = p.v[c][i];
    p.f[c][i] = fc;
    out.vf += vc * fc;
    out.vv += vc * vc;
    out.ff += fc * fc;
    out.vmax = fmax(out.vmax, fabs(restart_dt > real(0) ? dtfm * fc : vc));
  }
  out.fmax2 = out.ff;
  return out;
}

template <int D>
CULSM_HD void fire_back_body(const KernelData<D>& p, int64_t i, real dt, bool halfstepback) {
  CULSM_UNROLL
  for (int c = 0; c < D; ++c) {
    if (halfstepback) p.x[c][i] -= real(0.5) * dt * p.v[c][i];
    p.v[c][i] = 0;
  }
}

// Prescribed components have f = 0 and v = 0 here, so they do not move.
template <int D>
CULSM_HD void fire_move_body(const KernelData<D>& p, int64_t i, real dtv, bool mix, real scale1, real scale2) {
  const real dtfm = dtv / p.mass[p.type[i]];
  CULSM_UNROLL
  for (int c = 0; c < D; ++c) {
    const real fc = p.f[c][i];
    real vc = p.v[c][i] + dtfm * fc;
    if (mix) vc = scale1 * vc + scale2 * fc;
    p.v[c][i] = vc;
    p.x[c][i] += dtv * vc;
  }
}

// A load increment: every prescribed component moves by dload times its velocity (the arithmetic
// of a dynamic step's drift, initial_integrate, with DT = dload). With `extrapolate` each free
// component first repeats its move over the previous increment, x += x - x_prev: the secant
// predictor, exact for a linear response, so an elastic increment starts at its equilibrium to
// second order instead of at the old one with only the grips moved. xprev takes x before the move.
template <int D>
CULSM_HD void increment_body(const KernelData<D>& p, int64_t i, real dload, bool extrapolate) {
  const int32_t t = p.type[i];
  const int32_t mask = p.fixed_mask[t];
  CULSM_UNROLL
  for (int c = 0; c < D; ++c) {
    const real xc = p.x[c][i];
    if ((mask >> c) & 1) p.x[c][i] = xc + dload * p.v_fixed[3 * t + c];
    else if (extrapolate) p.x[c][i] = xc + (xc - p.xprev[c][i]);
    p.xprev[c][i] = xc;
  }
}

// After an increment that broke springs: its jump is no trend, so the next increment starts from
// here (a zero secant).
template <int D>
CULSM_HD void forget_increment_body(const KernelData<D>& p, int64_t i) {
  CULSM_UNROLL
  for (int c = 0; c < D; ++c) p.xprev[c][i] = p.x[c][i];
}

// Spring s beyond its limit at the relaxed positions: how far (r^2 / RC^2 > 1), else 0.
template <int D>
CULSM_HD real overstretch_body(const KernelData<D>& p, int64_t s) {
  const real r2 = spring_length2(p, s);
  const real code = p.code[s];
  return overstretched(code, r2) ? r2 / code : real(0);
}

}  // namespace culsm
