// Host-side preparation of the flat arrays every backend loads: per-type tables and padded
// spring arrays. Built once per load() from the System, shared by the CPU and CUDA backends.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "backend/backend.hpp"
#include "backend/kernel_data.hpp"
#include "model/system.hpp"
#include "model/topology.hpp"

namespace culsm {

struct FlatModel {
  int dim = 2;
  int64_t n = 0, m = 0;
  Adjacency adj;
  std::vector<int32_t> type;
  std::vector<real> mass, half_dt_over_m, v_fixed;  // per type (v_fixed: 3 per type)
  std::vector<int32_t> fixed_mask;
  std::vector<int32_t> si, sj;       // m + 1 (padding spring joins particle 0 to itself)
  std::vector<int32_t> stype;        // m (spring type of each flat spring)
  std::vector<real> k, r0, code;     // m + 1 (padding: k = 0, code = 0: never engaged)
  std::vector<int32_t> fixed_particles;  // indices of particles with any prescribed component
  std::vector<int64_t> anchor;           // per type: System::fix_anchor (-1: none)
  // Springs are reordered by their lower end so that both passes walk memory in particle order
  // (the file order, e.g. all horizontal springs and then all others, defeats the caches).
  // order[k] is the System index of flat spring k.
  std::vector<int64_t> order;
  // Blow-up detection: a particle that moves farther than the longest spring cutoff in one step
  // has left every regime the integrator resolves (a stable run moves ~omega dt * amplitude per
  // step, amplitude < RC), and the springs it passed can no longer break or hold it, so the state
  // would stay finite while being garbage. runaway_v2 = (max RC / dt)^2; infinite without springs.
  real max_cutoff = 0;
  real runaway_v2 = INFINITY;

  // Cutoff codes back in System order.
  void unpermute_codes(const std::vector<real>& flat, std::vector<real>& out) const;
};

FlatModel flatten(const System& sys);

// The whole model as one segment (backend.hpp).
Segment whole_segment(const FlatModel& model);
// Fills o.reaction and o.anchor with the part's types from the loaded system's per-type values.
void slice_types(const std::vector<std::array<real, 3>>& reaction, const std::vector<std::array<real, 3>>& anchor,
                 const Segment& part, Observation& o);

// The fused step's view of the springs (kernel_data.hpp, fused_particle_body): per adjacency slot
// one word holding the neighbour's index offset, the spring type and a broken flag (slot_word),
// and per parameter set (spring types with equal K, R0 and cutoff code share one) those three. Both ends of a spring hold their own flag and set
// it in the same step, because they evaluate the same r^2 from the same positions. Per slot that
// is 4 bytes instead of 32 (entry, other end, K, R0, code), which is what makes one pass over
// memory per step pay. Possible when every spring of a type has the type's K, R0 and RC (not
// lecs, whose R0 is per spring), there are at most kSlotTypeMask parameter sets, and every spring
// joins particles less than kSlotMaxOffset (8.4M) apart in index order (any spatially ordered
// input); build_slot_model returns false otherwise and the backend keeps the two-pass step.
struct SlotModel {
  std::vector<int32_t> word;   // width * n, slot-major; padding: offset 0, type 0 (never engaged)
  std::vector<SlotParams> params;  // per parameter set; set 0 is the padding type
  std::vector<int32_t> first_slot;  // m: the flat slot index (slot * n + i) of each spring's first end
};
bool build_slot_model(const FlatModel& model, SlotModel& out);

// Why a backend refuses --precision mixed for a scene build_slot_model rejects.
extern const char* const kMixedNeedsFused;

// half_dt_over_m depends on dt, so it is filled at run setup.
void set_time_step(FlatModel& model, real dt);

}  // namespace culsm
