// `minimize` and `quasistatic`: mechanical equilibrium by FIRE (physics/fire.hpp) and loading by
// increments of grip displacement, each relaxed and its avalanche of breaks resolved at that
// load. The increments run inside the time loop (app/group_run.cpp) as its steps, so thermo,
// dumps, checkpoints and `halt failure` work per increment exactly as per time step.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include "app/group_run.hpp"
#include "app/session.hpp"
#include "io/errors.hpp"
#include "model/stability.hpp"

namespace culsm {
namespace {

// Default move limit: 1% of the shortest rest length of a live spring (LAMMPS' dmax is 0.1
// length units whatever the scale; this is the same for our spacing-10 lattices and scale-free).
constexpr real kDmaxOfRestLength = 0.01;
// Relaxations that hit MAXITER are named one by one up to this many, then counted.
constexpr int64_t kMaxWarnings = 10;

const char* stop_name(FireStop stop) {
  switch (stop) {
    case FireStop::ftol: return "ftol";
    case FireStop::etol: return "etol";
    case FireStop::maxiter: return "maxiter";
    case FireStop::vdfmax: return "vdfmax";
    default: return "running";
  }
}

bool converged(FireStop stop) { return stop == FireStop::ftol || stop == FireStop::etol; }

// FIRE's dt and dmax where `min_modify` left them. dt: the Gershgorin bound of the velocity
// Verlet limit (2 / omega_max, which semi-implicit Euler shares) over tmax, so that FIRE's largest
// step tmax dt is the bound: the LAMMPS habit (dt the MD step, about a tenth of the limit). With
// dt at the bound itself FIRE's grown steps pass the limit, and every relaxation after a break
// then took about ten times the iterations (a 40 x 20 lattice to fracture: 206k against 21k,
// the same springs broken). dmax: kDmaxOfRestLength.
MinimizeRequest request_for(const Session& s, real ftol, int64_t maxiter, real etol, const Where& at) {
  if (!(ftol > 0) || !std::isfinite(ftol)) fail(at, "FTOL must be a positive number");
  if (maxiter < 1) fail(at, "MAXITER must be >= 1");
  if (!(etol >= 0) || !std::isfinite(etol)) fail(at, "ETOL must be a number >= 0");
  MinimizeRequest rq;
  rq.fire = s.minimize.fire;
  rq.ftol = ftol;
  rq.etol = etol;
  rq.maxiter = maxiter;
  if (rq.fire.dt <= 0) {
    rq.fire.dt = estimate_stability(s.sys).dt_max / rq.fire.tmax;
    if (!std::isfinite(rq.fire.dt)) rq.fire.dt = 1;  // nothing can vibrate: any step relaxes nothing
  }
  if (rq.fire.dmax <= 0) {
    real shortest = INFINITY;
    for (int64_t k = 0; k < s.sys.m(); ++k)
      if (!is_broken_for_good(s.sys.cutoff_code[k])) shortest = std::min(shortest, s.sys.r0[k]);
    rq.fire.dmax = std::isfinite(shortest) ? kDmaxOfRestLength * shortest : real(0.1);
  }
  return rq;
}

void warn_not_converged(const Where& at, const std::string& what, const MinimizeResult& r, real ftol) {
  std::fprintf(stderr,
               "culsm: warning: %s:%ld: %s: FIRE stopped by %s after %lld iterations with the largest force %.6g "
               "above FTOL %.6g (not at equilibrium)\n",
               at.file.c_str(), at.line, what.c_str(), stop_name(r.stop), static_cast<long long>(r.iterations), r.fmax,
               ftol);
}

// One load increment: displace, relax, then break and relax again until no spring at this load is
// beyond its limit.
struct Increments {
  Session& s;
  MinimizeRequest rq;
  real dload;
  Where at;
  int64_t unconverged = 0;
  int64_t iterations = 0, breaks = 0;

  void relax(int64_t step) {
    const MinimizeResult r = s.backend->minimize(rq);
    QuasiStaticTally& row = s.sys.qs_tally;
    row.iterations += r.iterations;
    row.fmax = r.fmax;
    iterations += r.iterations;
    if (converged(r.stop)) return;
    row.converged = 0;
    if (++unconverged <= kMaxWarnings)
      warn_not_converged(at, "quasistatic increment to step " + std::to_string(step), r, rq.ftol);
  }

  void operator()(int64_t count) {
    if (s.sys.qs_tally.reported) s.sys.qs_tally = QuasiStaticTally{};
    for (int64_t k = 1; k <= count; ++k) {
      const int64_t step = s.sys.step + k;
      s.backend->load_increment(dload);
      relax(step);
      bool broke_any = false;
      for (;;) {
        const int64_t broke = s.backend->break_overstretched(s.minimize.policy);
        if (broke == 0) break;
        broke_any = true;
        s.sys.qs_tally.breaks += broke;
        breaks += broke;
        relax(step);
      }
      if (broke_any) s.backend->forget_increment();
    }
  }
};

void ensure_backend(Session& s) {
  if (!s.backend) s.backend = choose_backend(s.options);
  if (s.backend_current) return;
  s.backend->load(s.sys);
  s.backend_current = true;
  const std::string where = s.backend->memory_report();
  if (!s.options.quiet && !where.empty()) std::printf("culsm: %s\n", where.c_str());
  s.provenance = provenance_of(*s.backend, s.options.precision);
}

}  // namespace

void minimize_command(Session& s, real ftol, int64_t maxiter, real etol, const Where& at) {
  check_ready(s.sys, at);
  if (s.ensemble) fail(at, "minimize: not available in an ensemble (run the scene alone)");
  const MinimizeRequest rq = request_for(s, ftol, maxiter, etol, at);
  ensure_backend(s);
  s.end_predictor();
  const auto t0 = std::chrono::steady_clock::now();
  const MinimizeResult r = s.backend->minimize(rq);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.backend->fetch(s.sys);
  s.touch(true);  // a later run reloads: the minimiser leaves its own forces
  if (!converged(r.stop)) warn_not_converged(at, "minimize", r, ftol);
  if (!s.options.quiet)
    std::printf("minimize: stopped by %s after %lld iterations in %.6g s on %s (%.4g us per iteration): largest "
                "force %.6g, energy %.17g\n",
                stop_name(r.stop), static_cast<long long>(r.iterations), seconds, s.backend->describe().c_str(),
                r.iterations > 0 ? 1e6 * seconds / static_cast<double>(r.iterations) : 0.0, r.fmax, r.energy);
}

void quasistatic_command(Session& s, real dload, int64_t n, real ftol, int64_t maxiter, real etol, bool upto,
                         const Where& at) {
  System& sys = s.sys;
  check_ready(sys, at);
  if (s.ensemble) fail(at, "quasistatic: not available in an ensemble (run the scene alone)");
  const int64_t end = upto ? n : sys.step + n;
  if (end < sys.step) fail(at, "quasistatic upto " + std::to_string(n) + ": already at step " + std::to_string(sys.step));
  Increments inc{s, request_for(s, ftol, maxiter, etol, at), dload, at};
  if (dload != sys.dt) {  // time counts load: increments x DLOAD (System::time)
    sys.time_origin = sys.time();
    sys.step_origin = sys.step;
    sys.dt = dload;
  }
  ensure_backend(s);
  s.quasistatic = true;

  std::vector<SceneRun> scenes(1);
  scenes[0].s = &s;
  scenes[0].part = s.backend->whole();
  DumpPipeline dumps;
  GroupRun group(*s.backend, sys, scenes, dumps, [](SceneRun&) {}, nullptr);
  group.set_advance([&inc](int64_t count) { inc(count); });
  const int64_t first = sys.step;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    group.run(end);
  } catch (...) {
    s.quasistatic = false;
    throw;
  }
  s.quasistatic = false;
  s.touch(true);  // the next run reloads the fetched state (x_prev too) and evaluates its own forces
  if (scenes[0].error) std::rethrow_exception(scenes[0].error);
  if (inc.unconverged > kMaxWarnings)
    std::fprintf(stderr, "culsm: warning: %s:%ld: quasistatic: %lld relaxations in all stopped before FTOL\n",
                 at.file.c_str(), at.line, static_cast<long long>(inc.unconverged));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!s.options.quiet) {
    std::printf("quasistatic: %lld increments in %.6g s on %s, %lld FIRE iterations, %lld springs broken\n",
                static_cast<long long>(sys.step - first), seconds, s.backend->describe().c_str(),
                static_cast<long long>(inc.iterations), static_cast<long long>(inc.breaks));
    if (scenes[0].halted)
      std::printf("halt: load fell below %g of its peak at step %lld\n", s.halt.fraction,
                  static_cast<long long>(sys.step));
  }
}

}  // namespace culsm
