// `run DT N [upto]`: checks, the time origin and the stability estimate, then the time loop
// (app/group_run.cpp) on this session's backend, or on the ensemble's (app/ensemble.cpp).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "app/ensemble.hpp"
#include "app/group_run.hpp"
#include "app/progress.hpp"
#include "app/session.hpp"
#include "io/errors.hpp"
#include "model/stability.hpp"
#include "version.hpp"

namespace culsm {
namespace {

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

}  // namespace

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

std::string provenance_of(const Backend& backend) {
  return std::string("culsm ") + CULSM_VERSION + " commit " + CULSM_GIT_COMMIT + " backend " + backend.describe() +
         " precision float64";
}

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
  if (s.ensemble) return s.ensemble->run(s, end);

  if (!s.backend) s.backend = choose_backend(s.options);
  if (!s.backend_current) {
    s.backend->load(sys);
    s.backend_current = true;
    const std::string where = s.backend->memory_report();
    if (!s.options.quiet && !where.empty()) std::printf("culsm: %s\n", where.c_str());
    s.provenance = provenance_of(*s.backend);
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
