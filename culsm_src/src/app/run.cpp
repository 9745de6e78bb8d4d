// `run DT N [upto]`: checks (the stability limit among them), the time origin, then the time loop
// (app/group_run.cpp) on this session's backend, or on the ensemble's (app/ensemble.cpp).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>

#include "app/ensemble.hpp"
#include "app/group_run.hpp"
#include "app/progress.hpp"
#include "app/session.hpp"
#include "io/errors.hpp"
#include "model/stability.hpp"
#include "version.hpp"

namespace culsm {
namespace {

// "2/omega_max = X", or the interval where its ends differ in six digits.
std::string sharp_limit_text(const SharpEstimate& e) {
  char lo[32], hi[32];
  std::snprintf(lo, sizeof lo, "%g", e.dt_stable());
  std::snprintf(hi, sizeof hi, "%g", e.dt_unstable());
  return std::string(lo) == hi ? std::string("2/omega_max = ") + hi
                               : std::string("2/omega_max in [") + lo + ", " + hi + "]";
}

// Velocity Verlet's stability limit (model/stability.hpp), before any step or output. The
// Gershgorin bound costs one pass over the springs; only a DT above it pays for Lanczos, which
// refuses the run (exit 3) when DT is above the sharp limit or within its uncertainty, and
// otherwise leaves a warning with the margin.
void check_stability(const System& sys, real dt, int threads, const Where& at) {
  const StabilityEstimate bound = estimate_stability(sys);
  if (dt <= bound.dt_max) return;
  const SharpEstimate sharp = sharp_stability(sys, bound.omega_max * bound.omega_max, dt, threads);
  const std::string where = at.file + ":" + std::to_string(at.line) + ": ";
  char text[512];
  if (dt > sharp.dt_stable()) {
    const bool certain = dt > sharp.dt_unstable();
    std::snprintf(text, sizeof text,
                  "run: DT %g %s the stability limit of velocity Verlet, %s (Lanczos, %d iterations; Gershgorin "
                  "bound 2/omega_max = %g): the run %s unstable; refused before the first step",
                  dt, certain ? "exceeds" : "is within the uncertainty of", sharp_limit_text(sharp).c_str(),
                  sharp.iterations, bound.dt_max, certain ? "is" : "may be");
    throw UnstableError(where + text);
  }
  std::fprintf(stderr,
               "culsm: warning: %sDT %g exceeds the stability estimate 2/omega_max = %g (Gershgorin bound) but is "
               "%.3g%% below the sharp limit %s (Lanczos, %d iterations)\n",
               where.c_str(), dt, bound.dt_max, 100 * (1 - dt / sharp.dt_stable()), sharp_limit_text(sharp).c_str(),
               sharp.iterations);
}

}  // namespace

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

std::unique_ptr<Backend> choose_backend(const Options& opt) {
  const bool gpu = cuda_compiled() && cuda_device_count() > 0;
  if (opt.backend == BackendChoice::cuda) {
    if (!cuda_compiled()) throw Error(kExitUsage, "--backend cuda: this culsm was built without CUDA");
    if (!gpu) throw Error(kExitUsage, "--backend cuda: no CUDA device is available");
    return make_cuda_backend(opt.step, opt.precision, opt.lanes);
  }
  if (opt.backend == BackendChoice::automatic && gpu) return make_cuda_backend(opt.step, opt.precision, opt.lanes);
  return make_cpu_backend(opt.threads, opt.step, opt.precision);
}

std::string provenance_of(const Backend& backend, Precision precision) {
  return std::string("culsm ") + CULSM_VERSION + " commit " + CULSM_GIT_COMMIT + " backend " + backend.describe() +
         " precision " + (precision == Precision::mixed ? "mixed" : "float64");
}

void run_command(Session& s, real dt, int64_t nsteps, bool upto, const Where& at) {
  System& sys = s.sys;
  check_ready(sys, at);
  s.end_predictor();
  const int64_t end = upto ? nsteps : sys.step + nsteps;
  if (end < sys.step) fail(at, "run upto " + std::to_string(nsteps) + ": already at step " + std::to_string(sys.step));
  // sys is current here: every run ends with the backend's state fetched (GroupRun::run, and an
  // ensemble unpacks each scene's part), and commands that change it reload the backend.
  check_stability(sys, dt, s.options.threads, at);
  if (dt != sys.dt) {  // a new time origin only when dt changes (see System::time)
    sys.time_origin = sys.time();
    sys.step_origin = sys.step;
    sys.dt = dt;
  }
  if (s.ensemble) return s.ensemble->run(s, end);

  if (!s.backend) s.backend = choose_backend(s.options);
  if (!s.backend_current) {
    s.backend->load(sys);
    s.backend_current = true;
    const std::string where = s.backend->memory_report();
    if (!s.options.quiet && !where.empty()) std::printf("culsm: %s\n", where.c_str());
    s.provenance = provenance_of(*s.backend, s.options.precision);
  }
  s.backend->setup({dt, sys.damping});

  std::vector<SceneRun> scenes(1);
  scenes[0].s = &s;
  scenes[0].part = s.backend->whole();
  DumpPipeline dumps;
  GroupRun group(*s.backend, sys, scenes, dumps, [](SceneRun&) {}, nullptr);
  const auto t0 = std::chrono::steady_clock::now();
  const int64_t first = sys.step;
  Progress progress(s.options.progress || (::isatty(2) && !s.options.quiet), sys.step, end);
  group.run(end, [&](int64_t step) { progress.update(step); });
  progress.finish(sys.step);
  if (scenes[0].error) std::rethrow_exception(scenes[0].error);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!s.options.quiet) {
    // As LAMMPS' "Loop time": the whole loop, outputs included.
    const double steps = static_cast<double>(sys.step - first);
    std::printf("Loop time of %.6g s on %s for %lld steps with %lld particles: %.4g particle-steps/s\n", seconds,
                s.backend->describe().c_str(), static_cast<long long>(sys.step - first),
                static_cast<long long>(sys.n()), seconds > 0 ? steps * static_cast<double>(sys.n()) / seconds : 0.0);
  }
  if (scenes[0].halted && !s.options.quiet)
    std::printf("halt: load fell below %g of its peak at step %lld\n", s.halt.fraction, static_cast<long long>(sys.step));
}

}  // namespace culsm
