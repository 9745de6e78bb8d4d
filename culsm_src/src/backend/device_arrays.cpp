#include "backend/device_arrays.hpp"

#include <algorithm>
#include <array>
#include <map>
#include <cmath>
#include <cstdlib>
#include <numeric>

namespace culsm {

FlatModel flatten(const System& sys) {
  FlatModel fm;
  fm.dim = sys.dim;
  fm.n = sys.n();
  fm.m = sys.m();
  fm.type = sys.type;
  const size_t nt = sys.ptypes.size();
  fm.mass.assign(nt, 0);
  fm.half_dt_over_m.assign(nt, 0);
  fm.v_fixed.assign(3 * nt, 0);
  fm.fixed_mask.assign(nt, 0);
  for (size_t t = 1; t < nt; ++t) {
    const auto& pt = sys.ptypes[t];
    fm.mass[t] = pt.mass;
    for (int c = 0; c < 3; ++c) {
      if (pt.fixed[c]) fm.fixed_mask[t] |= 1 << c;
      fm.v_fixed[3 * t + c] = pt.v_fixed[c];
    }
  }
  fm.order.resize(static_cast<size_t>(fm.m));
  std::iota(fm.order.begin(), fm.order.end(), int64_t{0});
  auto low_end = [&](int64_t s) { return std::min(sys.si[s], sys.sj[s]); };
  std::stable_sort(fm.order.begin(), fm.order.end(), [&](int64_t a, int64_t b) { return low_end(a) < low_end(b); });
  auto gather = [&](const auto& src, auto& dst) {
    dst.resize(static_cast<size_t>(fm.m));
    for (int64_t s = 0; s < fm.m; ++s) dst[s] = src[fm.order[s]];
  };
  gather(sys.si, fm.si);
  gather(sys.sj, fm.sj);
  gather(sys.k, fm.k);
  gather(sys.r0, fm.r0);
  gather(sys.cutoff_code, fm.code);
  gather(sys.stype, fm.stype);
  fm.adj = build_adjacency(fm.n, fm.si, fm.sj);
  fm.si.push_back(0);
  fm.sj.push_back(0);
  fm.k.push_back(0);
  fm.r0.push_back(0);
  fm.code.push_back(0);
  for (int64_t s = 0; s < fm.m; ++s) fm.max_cutoff = std::max(fm.max_cutoff, std::sqrt(std::fabs(fm.code[s])));
  for (int64_t i = 0; i < sys.n(); ++i)
    if (fm.fixed_mask[sys.type[i]] != 0) fm.fixed_particles.push_back(static_cast<int32_t>(i));
  fm.anchor.assign(sys.ptypes.size(), -1);
  for (size_t t = 0; t < sys.fix_anchor.size() && t < fm.anchor.size(); ++t) fm.anchor[t] = sys.fix_anchor[t];
  return fm;
}

Segment whole_segment(const FlatModel& model) {
  return {0, model.n, 0, model.m, 0, static_cast<int>(model.mass.size()) - 1};
}

void slice_types(const std::vector<std::array<real, 3>>& reaction, const std::vector<std::array<real, 3>>& anchor,
                 const Segment& part, Observation& o) {
  o.reaction.assign(static_cast<size_t>(part.ntypes) + 1, {0, 0, 0});
  o.anchor.assign(static_cast<size_t>(part.ntypes) + 1, {0, 0, 0});
  for (int t = 1; t <= part.ntypes; ++t) {
    o.reaction[t] = reaction[part.t0 + t];
    o.anchor[t] = anchor[part.t0 + t];
  }
}

const char* const kMixedNeedsFused =
    "--precision mixed runs on the fused step, which this scene cannot use (a spring type whose "
    "springs differ in K or R0, more than 127 distinct (K, R0, RC), or springs more than 8.4M particle "
    "indices apart); run it in float64";

bool build_slot_model(const FlatModel& model, SlotModel& out) {
  int32_t ntypes = 0;
  for (const int32_t t : model.stype) ntypes = std::max(ntypes, t);
  std::vector<real> k(ntypes + 1, 0), r0(ntypes + 1, 0), code(ntypes + 1, 0);
  std::vector<bool> seen(ntypes + 1, false);
  for (int64_t s = 0; s < model.m; ++s) {
    const int32_t t = model.stype[s];
    const real live = model.code[s];  // 0 when broken: its type's code comes from another spring
    if (!seen[t]) {
      k[t] = model.k[s];
      r0[t] = model.r0[s];
      seen[t] = true;
    }
    if (model.k[s] != k[t] || model.r0[s] != r0[t]) return false;
    if (live != 0) {
      if (code[t] != 0 && code[t] != live) return false;
      code[t] = live;
    }
  }
  // Spring types with the same K, R0 and code share one entry: a packed ensemble of scenes of
  // one material has each scene's types again (app/ensemble.cpp), but needs only one table.
  std::map<std::array<real, 3>, int32_t> sets{{{0, 0, 0}, 0}};  // entry 0: the padding type
  std::vector<int32_t> set_of(ntypes + 1, 0);
  for (int32_t t = 1; t <= ntypes; ++t) {
    if (!seen[t]) continue;
    const std::array<real, 3> params{k[t], r0[t], code[t]};
    set_of[t] = sets.emplace(params, static_cast<int32_t>(sets.size())).first->second;
  }
  if (sets.size() - 1 > static_cast<size_t>(kSlotTypeMask)) return false;
  for (int64_t s = 0; s < model.m; ++s)
    if (std::abs(int64_t{model.sj[s]} - model.si[s]) > kSlotMaxOffset) return false;
  out.params.assign(sets.size(), SlotParams{});
  for (const auto& [params, index] : sets) out.params[index] = SlotParams{params[0], params[1], params[2], 0};
  const int64_t n = model.n, width = model.adj.width;
  out.word.assign(static_cast<size_t>(width * n), slot_word(0, 0, false));
  out.first_slot.assign(static_cast<size_t>(model.m), 0);
  for (int64_t slot = 0; slot < width; ++slot)
    for (int64_t i = 0; i < n; ++i) {
      const int64_t at = slot * n + i;
      const int32_t e = model.adj.entry[at], s = e >> 1;
      if (s == model.m) continue;  // padding
      const int32_t j = (e & 1) ? model.si[s] : model.sj[s];
      out.word[at] = slot_word(j - i, set_of[model.stype[s]], model.code[s] == 0);
      if ((e & 1) == 0) out.first_slot[s] = static_cast<int32_t>(at);
    }
  return true;
}

void FlatModel::unpermute_codes(const std::vector<real>& flat, std::vector<real>& out) const {
  out.resize(static_cast<size_t>(m));
  for (int64_t s = 0; s < m; ++s) out[order[s]] = flat[s];
}

void set_time_step(FlatModel& model, real dt) {
  for (size_t t = 1; t < model.mass.size(); ++t)
    model.half_dt_over_m[t] = model.mass[t] > 0 ? real(0.5) * dt / model.mass[t] : real(0);
  const real v = model.max_cutoff / dt;
  model.runaway_v2 = model.max_cutoff > 0 ? v * v : INFINITY;
}

}  // namespace culsm
