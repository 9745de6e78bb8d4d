// `run DT N [upto]`: the time loop. The backend advances in batches that end exactly at the next
// step where something must happen (thermo, dump, checkpoint, halt check, finiteness check), so
// the GPU runs batches without host synchronisation and output costs only what was asked for.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "app/dump_pipeline.hpp"
#include "app/progress.hpp"
#include "app/session.hpp"
#include "io/errors.hpp"
#include "io/restart.hpp"
#include "model/stability.hpp"
#include "version.hpp"

namespace culsm {
namespace {

// Non-finite state is looked for at every event and at least this often (steps).
constexpr int64_t kFiniteCheckInterval = 1000;
// Without thermo, `halt failure` looks at the reaction this often.
constexpr int64_t kDefaultHaltInterval = 100;

void check_ready(const System& sys, const Where& at) {
  for (int t = 1; t <= sys.ntypes(); ++t) {
    if (!sys.ptypes[t].mass_set) {
      const bool used = std::find(sys.type.begin(), sys.type.end(), t) != sys.type.end();
      if (used) fail(at, "run: particle type " + std::to_string(t) + " has no mass (Masses section or mass command)");
    }
  }
  std::vector<bool> used(sys.stypes.size(), false);
  for (const int32_t t : sys.stype) used[t] = true;
  for (size_t t = 1; t < sys.stypes.size(); ++t)
    if (used[t] && !sys.stypes[t].defined)
      fail(at, "run: spring type " + std::to_string(t) + " has no 'bond' definition");
}

bool due(int64_t step, int64_t every) { return every > 0 && step % every == 0; }
int64_t next_multiple(int64_t step, int64_t every) { return (step / every + 1) * every; }

// Mean magnitude of the fixed types' reactions: the specimen's load for `halt failure`.
real load_of(const System& sys, const Observation& obs) {
  real total = 0;
  int count = 0;
  for (int t = 1; t <= sys.ntypes(); ++t) {
    if (!sys.ptypes[t].is_fixed()) continue;
    real r2 = 0;
    for (int c = 0; c < sys.dim; ++c) r2 += obs.reaction[t][c] * obs.reaction[t][c];
    total += std::sqrt(r2);
    ++count;
  }
  return count ? total / count : 0;
}

std::unique_ptr<Backend> choose_backend(const Options& opt) {
  const bool gpu = cuda_compiled() && cuda_device_count() > 0;
  if (opt.backend == BackendChoice::cuda) {
    if (!cuda_compiled()) throw Error(kExitUsage, "--backend cuda: this culsm was built without CUDA");
    if (!gpu) throw Error(kExitUsage, "--backend cuda: no CUDA device is available");
    return make_cuda_backend(opt.step);
  }
  if (opt.backend == BackendChoice::automatic && gpu) return make_cuda_backend(opt.step);
  return make_cpu_backend(opt.threads, opt.step);
}

class Events {
 public:
  Events(Session& s) : s_(s) {}

  // Writes whatever is due at the current step. Returns true when the halt condition is met.
  bool handle(bool run_end) {
    System& sys = s_.sys;
    const int64_t bad = s_.backend->first_unstable();
    if (bad >= 0) {
      s_.backend->fetch(sys);
      throw UnstableError("step " + std::to_string(sys.step) + ": particle id " + std::to_string(sys.id[bad]) +
                          " has a non-finite position or velocity, or moved more than the longest spring cutoff in one"
                          " step: the run is unstable (time step too large?)");
    }
    const bool new_step = sys.step != s_.last_output_step;
    bool halt = false;
    const bool thermo_due = s_.thermo && new_step && (due(sys.step, s_.thermo->every()) || run_end);
    const bool halt_due = s_.halt.active && due(sys.step, halt_interval());
    if (thermo_due || halt_due) {
      const Observation obs = s_.backend->observe();
      if (!std::isfinite(obs.pe) || !std::isfinite(obs.ke))
        throw UnstableError("step " + std::to_string(sys.step) + ": non-finite energy");
      if (thermo_due) s_.thermo->write(sys, obs, s_.provenance);
      if (halt_due) {
        const real load = load_of(sys, obs);
        if (load > sys.halt_peak) sys.halt_peak = load;
        halt = sys.halt_peak > 0 && load < s_.halt.fraction * sys.halt_peak;
        if (halt && !thermo_due && s_.thermo) s_.thermo->write(sys, obs, s_.provenance);
      }
    }
    if (new_step) {
      std::vector<const DumpSpec*> dumps_due;
      for (const DumpSpec& d : s_.dumps)
        if (due(sys.step, d.every)) dumps_due.push_back(&d);
      dumps_.take(*s_.backend, sys, dumps_due);
      if (due(sys.step, s_.restart.every) && sys.step > 0) {
        // Dumps in flight read only what a fetch leaves alone (ids, types, a 2D scene's z).
        s_.backend->fetch(sys);
        write_restart(sys, dump_path(s_.restart.pattern, sys.step));
      }
    }
    s_.last_output_step = sys.step;
    return halt;
  }

  // Every dump of the run is on disk (call before the state or the script moves on).
  void finish() { dumps_.finish(); }

  int64_t halt_interval() const { return s_.thermo ? s_.thermo->every() : kDefaultHaltInterval; }

  int64_t next_event(int64_t step, int64_t end) const {
    int64_t next = std::min(end, next_multiple(step, kFiniteCheckInterval));
    if (s_.thermo) next = std::min(next, next_multiple(step, s_.thermo->every()));
    for (const DumpSpec& d : s_.dumps) next = std::min(next, next_multiple(step, d.every));
    if (s_.restart.every > 0) next = std::min(next, next_multiple(step, s_.restart.every));
    if (s_.halt.active) next = std::min(next, next_multiple(step, halt_interval()));
    return next;
  }

 private:
  Session& s_;
  DumpPipeline dumps_;
};

}  // namespace

void run_command(Session& s, real dt, int64_t nsteps, bool upto, const Where& at) {
  System& sys = s.sys;
  check_ready(sys, at);
  const int64_t end = upto ? nsteps : sys.step + nsteps;
  if (end < sys.step) fail(at, "run upto " + std::to_string(nsteps) + ": already at step " + std::to_string(sys.step));
  if (dt != sys.dt) {  // a new time origin only when dt changes (see System::time)
    sys.time_origin = sys.time();
    sys.step_origin = sys.step;
    sys.dt = dt;
  }
  const StabilityEstimate est = estimate_stability(sys);
  if (dt > est.dt_max)
    std::fprintf(stderr, "culsm: warning: %s:%ld: DT %g exceeds the stability estimate 2/omega_max = %g\n",
                 at.file.c_str(), at.line, dt, est.dt_max);
  if (!s.backend) s.backend = choose_backend(s.options);
  if (!s.backend_current) {
    s.backend->load(sys);
    s.backend_current = true;
    const std::string where = s.backend->memory_report();
    if (!s.options.quiet && !where.empty()) std::printf("culsm: %s\n", where.c_str());
    s.provenance = std::string("culsm ") + CULSM_VERSION + " commit " + CULSM_GIT_COMMIT + " backend " +
                   s.backend->describe() + " precision float64";
  }
  s.backend->setup({dt, sys.damping});

  Events events(s);
  const auto t0 = std::chrono::steady_clock::now();
  const int64_t first = sys.step;
  Progress progress(s.options.progress || (::isatty(2) && !s.options.quiet), sys.step, end);
  bool halted = events.handle(sys.step == end);
  while (sys.step < end && !halted) {
    const int64_t next = events.next_event(sys.step, end);
    s.backend->advance(next - sys.step);
    sys.step = next;
    halted = events.handle(sys.step == end);
    progress.update(sys.step);
  }
  progress.finish(sys.step);
  events.finish();
  s.backend->fetch(sys);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!s.options.quiet) {
    // As LAMMPS' "Loop time": the whole loop, outputs included.
    const double steps = static_cast<double>(sys.step - first);
    std::printf("Loop time of %.6g s on %s for %lld steps with %lld particles: %.4g particle-steps/s\n", seconds,
                s.backend->describe().c_str(), static_cast<long long>(sys.step - first),
                static_cast<long long>(sys.n()), seconds > 0 ? steps * static_cast<double>(sys.n()) / seconds : 0.0);
  }
  if (halted && !s.options.quiet)
    std::printf("halt: load fell below %g of its peak at step %lld\n", s.halt.fraction, static_cast<long long>(sys.step));
}

}  // namespace culsm
