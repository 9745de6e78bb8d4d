// CPU backend: the shared kernel bodies (kernel_data.hpp) in OpenMP loops with a static schedule.
// Every loop writes only its own element, and reductions sum fixed-size blocks in block order, so
// results are bitwise identical for any thread count.
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "backend/backend.hpp"
#include "backend/device_arrays.hpp"
#include "backend/kernel_data.hpp"
#include "io/errors.hpp"

namespace culsm {
namespace {

constexpr int64_t kReduceBlock = 1024;

// Sum of term(e) over [first, first + count): partial sums of fixed blocks counted from first,
// then the partials in order.
template <typename Term>
real block_sum(int64_t first, int64_t count, int threads, Term term) {
  const int64_t nblocks = (count + kReduceBlock - 1) / kReduceBlock;
  std::vector<real> partial(static_cast<size_t>(nblocks), 0);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int64_t b = 0; b < nblocks; ++b) {
    real acc = 0;
    const int64_t end = first + std::min(count, (b + 1) * kReduceBlock);
    for (int64_t e = first + b * kReduceBlock; e < end; ++e) acc += term(e);
    partial[b] = acc;
  }
  real total = 0;
  for (const real p : partial) total += p;
  return total;
}

class CpuBackend final : public Backend {
 public:
  // threads = 0: as many as pay off. A step costs ~10 ns per particle and a parallel region's
  // barriers ~1-5 us (much more when the cores are shared), so small scenes get fewer threads;
  // the results do not depend on the count.
  CpuBackend(int threads, StepChoice step, Precision precision)
      : requested_(threads), threads_(threads > 0 ? threads : omp_get_max_threads()), step_(step),
        mixed_(precision == Precision::mixed) {}

  std::string describe() const override {
    return "cpu threads " + std::to_string(threads_) + (fused_ ? " fused" : "");
  }

  void load(const System& sys) override {
    model_ = flatten(sys);
    if (requested_ <= 0) {
      constexpr int64_t kParticlesPerThread = 2048;
      const int64_t useful = std::max<int64_t>(1, model_.n / kParticlesPerThread);
      threads_ = static_cast<int>(std::min<int64_t>(useful, omp_get_max_threads()));
    }
    // The two-pass step (one square root per spring) is the faster one on CPUs. The fused step,
    // the GPU's, runs here on request: the tests use it to show that both steps give the same bits.
    fused_ = (step_ == StepChoice::fused || step_ == StepChoice::persistent || step_ == StepChoice::resident ||
              step_ == StepChoice::cluster || mixed_) &&
             build_slot_model(model_, slots_);
    if (mixed_ && !fused_) throw Error(kExitUsage, kMixedNeedsFused);
    for (int c = 0; c < model_.dim; ++c) {  // a 2D scene carries no z arrays
      x_[c] = sys.x[c];
      v_[c] = sys.v[c];
      f_[c] = sys.f[c];
      fs_[c].assign(fused_ ? 0 : static_cast<size_t>(model_.m) + 1, 0);
      xn_[c].assign(fused_ && !mixed_ ? static_cast<size_t>(model_.n) : 0, 0);
      for (auto* a : {&xr_[c], &u_[c], &un_[c], &vm_[c]}) a->assign(mixed_ ? static_cast<size_t>(model_.n) : 0, 0);
      xprev_[c] = sys.x_prev[c];
    }
    forces_valid_ = sys.forces_valid;
  }

  void setup(const RunParams& params) override {
    params_ = params;
    set_time_step(model_, params.dt);
    if (!forces_valid_) {
      dispatch([&](auto p) { evaluate_forces(p); });
      forces_valid_ = true;
    }
  }

  void advance(int64_t nsteps) override {
    for (int64_t done = 0; done < nsteps;) {  // mixed: a new reference every kMixedMaxBatch steps
      const int64_t batch = mixed_ ? std::min(nsteps - done, kMixedMaxBatch) : nsteps;
      dispatch([&](auto p) { run_steps(p, batch); });
      done += batch;
    }
  }

  void fetch(System& sys) override {
    for (int c = 0; c < model_.dim; ++c) {
      sys.x[c] = x_[c];
      sys.v[c] = v_[c];
      sys.f[c] = f_[c];
      sys.x_prev[c] = xprev_[c];
    }
    model_.unpermute_codes(model_.code, sys.cutoff_code);
    sys.forces_valid = forces_valid_;
  }

  Segment whole() const override { return whole_segment(model_); }

  std::vector<Observation> observe(const std::vector<Segment>& parts) override {
    std::vector<std::array<real, 3>> reaction, anchor;
    dispatch([&](auto p) { per_type_into(p, reaction, anchor); });
    std::vector<Observation> out(parts.size());
    for (size_t k = 0; k < parts.size(); ++k) {
      dispatch([&](auto p) { totals_into(p, parts[k], out[k]); });
      slice_types(reaction, anchor, parts[k], out[k]);
    }
    return out;
  }

  // The host is the device: the copy is done when this returns.
  std::unique_ptr<PendingCopy> copy_motion(real* out, const Segment& part) override {
    const size_t n = static_cast<size_t>(part.n);
    for (int c = 0; c < model_.dim; ++c) {
      std::copy_n(x_[c].begin() + part.p0, n, out + c * n);
      std::copy_n(v_[c].begin() + part.p0, n, out + (model_.dim + c) * n);
    }
    struct Done final : PendingCopy {
      void wait() override {}
    };
    return std::make_unique<Done>();
  }

  void stress(std::array<std::vector<real>, 6>& out, const Segment& part) override {
    for (auto& a : out) a.assign(static_cast<size_t>(part.n), 0);
    dispatch([&](auto p) {
#pragma omp parallel for schedule(static) num_threads(threads_)
      for (int64_t k = 0; k < part.n; ++k) {
        real s[6];
        stress_body(p, part.p0 + k, s);
        for (int q = 0; q < 6; ++q) out[q][k] = s[q];
      }
    });
  }

  MinimizeResult minimize(const MinimizeRequest& rq) override {
    MinimizeResult out;
    dispatch([&](auto p) { out = run_fire(p, rq); });
    forces_valid_ = false;  // the minimiser's forces, not a step's
    return out;
  }

  int64_t break_overstretched(BreakPolicy policy) override {
    int64_t count = 0;
    dispatch([&](auto p) { count = break_springs(p, policy); });
    if (count > 0) forces_valid_ = false;
    return count;
  }

  void load_increment(real dload) override {
    const bool extrapolate = !xprev_[0].empty();
    for (int c = 0; c < model_.dim; ++c) xprev_[c].resize(static_cast<size_t>(model_.n));
    dispatch([&](auto p) {
#pragma omp parallel for schedule(static) num_threads(threads_)
      for (int64_t i = 0; i < p.n; ++i) increment_body(p, i, dload, extrapolate);
    });
    forces_valid_ = false;
  }

  void forget_increment() override {
    dispatch([&](auto p) {
#pragma omp parallel for schedule(static) num_threads(threads_)
      for (int64_t i = 0; i < p.n; ++i) forget_increment_body(p, i);
    });
  }

  int64_t first_unstable() override {
    int64_t first = model_.n;
    dispatch([&](auto p) {
#pragma omp parallel for schedule(static) reduction(min : first) num_threads(threads_)
      for (int64_t i = 0; i < model_.n; ++i)
        if (!finite_body(p, i)) first = std::min(first, i);
    });
    return first == model_.n ? -1 : first;
  }

 private:
  template <int D>
  KernelData<D> view() {
    KernelData<D> p;
    p.n = model_.n;
    p.m = model_.m;
    p.width = model_.adj.width;
    for (int c = 0; c < D; ++c) {
      p.x[c] = x_[c].data();
      p.v[c] = v_[c].data();
      p.f[c] = f_[c].data();
      p.fs[c] = fs_[c].data();
      p.xprev[c] = xprev_[c].data();
    }
    p.type = model_.type.data();
    p.mass = model_.mass.data();
    p.half_dt_over_m = model_.half_dt_over_m.data();
    p.fixed_mask = model_.fixed_mask.data();
    p.v_fixed = model_.v_fixed.data();
    p.si = model_.si.data();
    p.sj = model_.sj.data();
    p.k = model_.k.data();
    p.r0 = model_.r0.data();
    p.code = model_.code.data();
    p.entry = model_.adj.entry.data();
    p.dt = params_.dt;
    p.damping = params_.damping;
    p.runaway_v2 = model_.runaway_v2;
    if (fused_) {
      p.word = slots_.word.data();
      p.slot_params = slots_.params.data();
      p.first_slot = slots_.first_slot.data();
      for (int c = 0; c < D; ++c) p.xn[c] = xn_[c].data();
    }
    if (mixed_)
      for (int c = 0; c < D; ++c) {
        p.xr[c] = xr_[c].data();
        p.u[c] = u_[c].data();
        p.un[c] = un_[c].data();
        p.vm[c] = vm_[c].data();
      }
    return p;
  }

  template <typename Fn>
  void dispatch(Fn&& fn) {
    if (model_.dim == 2) fn(view<2>());
    else fn(view<3>());
  }

  template <int D>
  void evaluate_forces(const KernelData<D>& p) {
    const int64_t n = p.n, m = p.m;
#pragma omp parallel num_threads(threads_)
    {
      if (fused_) {
#pragma omp for schedule(static)
        for (int64_t i = 0; i < n; ++i) fused_force_body(p, i);
#pragma omp for schedule(static)
        for (int64_t s = 0; s < m; ++s) sync_code_body(p, s);
      } else {
#pragma omp for simd schedule(simd : static)
        for (int64_t s = 0; s < m; ++s) spring_body(p, s);
#pragma omp for schedule(static)
        for (int64_t i = 0; i < n; ++i) force_body(p, i);
      }
    }
  }

  // The fused step: one parallel region per batch, the batch written once for CPU and CUDA
  // (kernel_data.hpp, fused_batch_body); each thread takes one contiguous share of every pass,
  // as schedule(static) would.
  template <int D, int W, bool Mixed>
  void run_fused_steps(const KernelData<D>& shared, int64_t nsteps) {
#pragma omp parallel num_threads(threads_)
    {
      const int64_t t = omp_get_thread_num(), nt = omp_get_num_threads();
      const auto share = [t, nt](int64_t count, const auto& fn) {
        const int64_t chunk = (count + nt - 1) / nt, lo = std::min(count, t * chunk);
        const int64_t hi = std::min(count, lo + chunk);
        for (int64_t k = lo; k < hi; ++k) fn(k);
      };
      fused_batch_body<D, W, Mixed>(shared, nsteps, share, [] {
#pragma omp barrier
      });
    }
  }

  // Called inside a parallel region: a worksharing loop over particles.
  template <int D, int W, StepEnd End>
  static void particle_pass(const KernelData<D>& p, int64_t n) {
#pragma omp for simd schedule(simd : static)
    for (int64_t i = 0; i < n; ++i) particle_body<D, W, End>(p, i);
  }

  template <int D>
  void run_steps(const KernelData<D>& p, int64_t nsteps) {
    with_width(p.width, [&](auto width) { run_steps_w<D, decltype(width)::value>(p, nsteps); });
  }

  template <int D, int W>
  void run_steps_w(const KernelData<D>& shared, int64_t nsteps) {
    if (fused_ && mixed_) return run_fused_steps<D, W, true>(shared, nsteps);
    if (fused_) return run_fused_steps<D, W, false>(shared, nsteps);
    const int64_t n = shared.n, m = shared.m;
#pragma omp parallel num_threads(threads_)
    {
      // A private copy: stores through the arrays cannot alias it, so the array pointers stay in
      // registers and the loops vectorise.
      const KernelData<D> p = shared;
#pragma omp for simd schedule(simd : static)
      for (int64_t i = 0; i < n; ++i) initial_body(p, i);
      for (int64_t step = 0; step < nsteps; ++step) {
#pragma omp for simd schedule(simd : static)
        for (int64_t s = 0; s < m; ++s) spring_body(p, s);
        if (step + 1 < nsteps) particle_pass<D, W, StepEnd::fused_next_initial>(p, n);
        else particle_pass<D, W, StepEnd::final_only>(p, n);
      }
    }
  }

  // The FIRE iteration (physics/fire.hpp) over the passes of kernel_data.hpp.
  template <int D>
  MinimizeResult run_fire(const KernelData<D>& p, const MinimizeRequest& rq) {
    const int64_t n = p.n;
#pragma omp parallel for schedule(static) num_threads(threads_)
    for (int64_t i = 0; i < n; ++i)
      for (int c = 0; c < D; ++c) p.v[c][i] = 0;
    FireSums sums = fire_forces(p, 0);
    FireControl ctl = fire_start(rq.fire, rq.ftol, rq.etol, rq.maxiter, sums.energy);
    for (;;) {
      fire_begin(ctl, sums);
      if (ctl.stop != FireStop::running) break;
      if (ctl.restart) {
#pragma omp parallel for schedule(static) num_threads(threads_)
        for (int64_t i = 0; i < n; ++i) fire_back_body(p, i, ctl.dt, ctl.prm.halfstepback);
        sums = fire_forces(p, ctl.dt);
      }
      fire_limit(ctl, sums.vmax);
#pragma omp parallel for schedule(static) num_threads(threads_)
      for (int64_t i = 0; i < n; ++i) fire_move_body(p, i, ctl.dtv, ctl.mix, ctl.scale1, ctl.scale2);
      sums = fire_forces(p, 0);
      fire_end(ctl, sums);
      if (ctl.stop != FireStop::running) break;
    }
#pragma omp parallel for schedule(static) num_threads(threads_)
    for (int64_t i = 0; i < n; ++i)
      for (int c = 0; c < D; ++c) p.v[c][i] = 0;
    return {ctl.iter, ctl.stop, std::sqrt(sums.fmax2), sums.energy};
  }

  // relax_force_body over every particle, its terms reduced by fire_tree: per block of
  // kFireBlock particles, then the block partials in groups of kFireBlock until one is left.
  template <int D>
  FireSums fire_forces(const KernelData<D>& p, real restart_dt) {
    const int64_t nblocks = (p.n + kFireBlock - 1) / kFireBlock;
    fire_partial_.assign(static_cast<size_t>(std::max<int64_t>(nblocks, 1)), FireSums{});
#pragma omp parallel for schedule(static) num_threads(threads_)
    for (int64_t b = 0; b < nblocks; ++b) {
      FireSums t[kFireBlock];
      const int64_t first = b * kFireBlock;
      for (int k = 0; k < kFireBlock; ++k)
        if (first + k < p.n) t[k] = relax_force_body(p, first + k, restart_dt);
      fire_tree(t);
      fire_partial_[b] = t[0];
    }
    while (fire_partial_.size() > 1) {
      const size_t groups = (fire_partial_.size() + kFireBlock - 1) / kFireBlock;
      for (size_t g = 0; g < groups; ++g) {
        FireSums t[kFireBlock];
        for (size_t k = 0; k < kFireBlock && g * kFireBlock + k < fire_partial_.size(); ++k)
          t[k] = fire_partial_[g * kFireBlock + k];
        fire_tree(t);
        fire_partial_[g] = t[0];
      }
      fire_partial_.resize(groups);
    }
    return fire_partial_[0];
  }

  // Breaks by the policy the springs overstretch_body finds; ties of `one` go to the lowest index.
  template <int D>
  int64_t break_springs(const KernelData<D>& p, BreakPolicy policy) {
    const int64_t m = p.m;
    int64_t count = 0;
    real best = 0;
    int64_t worst = -1;
#pragma omp parallel num_threads(threads_)
    {
      real my_best = 0;
      int64_t my_worst = -1, my_count = 0;
#pragma omp for schedule(static) nowait
      for (int64_t s = 0; s < m; ++s) {
        const real over = overstretch_body(p, s);
        if (over <= 0) continue;
        ++my_count;
        if (over > my_best) {  // ascending s within a thread: the first of equals is kept
          my_best = over;
          my_worst = s;
        }
      }
#pragma omp critical
      {
        count += my_count;
        if (my_worst >= 0 && (my_best > best || (my_best == best && my_worst < worst))) {
          best = my_best;
          worst = my_worst;
        }
      }
    }
    if (count == 0) return 0;
    if (policy == BreakPolicy::one) {
      p.code[worst] = 0;
      return 1;
    }
#pragma omp parallel for schedule(static) num_threads(threads_)
    for (int64_t s = 0; s < m; ++s)
      if (overstretch_body(p, s) > 0) p.code[s] = 0;
    return count;
  }

  template <int D>
  void totals_into(const KernelData<D>& p, const Segment& part, Observation& o) {
    o.pe = block_sum(part.s0, part.m, threads_, [&](int64_t s) { return spring_energy_body(p, s); });
    o.ke = block_sum(part.p0, part.n, threads_, [&](int64_t i) { return kinetic_energy_body(p, i); });
    int64_t broken = 0;
#pragma omp parallel for schedule(static) reduction(+ : broken) num_threads(threads_)
    for (int64_t s = part.s0; s < part.s0 + part.m; ++s) broken += broken_body(p, s) ? 1 : 0;
    o.broken = broken;
    o.intact = part.m - broken;
  }

  // Reactions and anchor positions of every particle type of the loaded system.
  template <int D>
  void per_type_into(const KernelData<D>& p, std::vector<std::array<real, 3>>& reaction,
                     std::vector<std::array<real, 3>>& anchor) {
    reaction.assign(model_.mass.size(), {0, 0, 0});
    for (const int32_t i : model_.fixed_particles) {  // few particles: serial, fixed order
      auto& r = reaction[p.type[i]];
      for (int slot = 0; slot < p.width; ++slot) {
        real d[D];
        const real fac = slot_force(p, i, p.entry[slot * p.n + i], d);
        for (int c = 0; c < D; ++c) r[c] += fac * d[c];
      }
    }
    anchor.assign(model_.anchor.size(), {0, 0, 0});
    for (size_t t = 0; t < model_.anchor.size(); ++t)
      if (model_.anchor[t] >= 0)
        for (int c = 0; c < D; ++c) anchor[t][c] = p.x[c][model_.anchor[t]];
  }

  int requested_;
  int threads_;
  StepChoice step_;
  FlatModel model_;
  RunParams params_;
  bool mixed_;
  std::array<std::vector<real>, 3> x_, v_, f_, fs_, xn_, xprev_;
  std::array<std::vector<float>, 3> xr_, u_, un_, vm_;  // mixed precision only
  bool forces_valid_ = false;
  bool fused_ = false;
  SlotModel slots_;
  std::vector<FireSums> fire_partial_;
};

}  // namespace

std::unique_ptr<Backend> make_cpu_backend(int threads, StepChoice step, Precision precision) {
  return std::make_unique<CpuBackend>(threads, step, precision);
}

}  // namespace culsm
