#include "app/group_run.hpp"

#include <algorithm>
#include <cmath>

#include "io/errors.hpp"
#include "io/restart.hpp"

namespace culsm {
namespace {

// Non-finite state is looked for at every event and at least this often (steps).
constexpr int64_t kFiniteCheckInterval = 1000;
// Without thermo, `halt failure` looks at the reaction this often.
constexpr int64_t kDefaultHaltInterval = 100;

bool due(int64_t step, int64_t every) { return every > 0 && step % every == 0; }
int64_t next_multiple(int64_t step, int64_t every) { return (step / every + 1) * every; }
int64_t halt_interval(const Session& s) { return s.thermo ? s.thermo->every() : kDefaultHaltInterval; }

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

// A quasistatic row carries the increments' tally since the previous row.
void write_thermo(Session& s, const Observation& o) {
  s.thermo->write(s.sys, o, s.provenance, s.quasistatic);
  if (s.quasistatic) s.sys.qs_tally.reported = 1;
}

}  // namespace

GroupRun::GroupRun(Backend& backend, System& loaded, std::vector<SceneRun>& scenes, DumpPipeline& dumps,
                   Unpack unpack, Repack repack)
    : backend_(backend), loaded_(loaded), scenes_(scenes), dumps_(dumps), unpack_(std::move(unpack)),
      repack_(std::move(repack)) {}

bool GroupRun::any_active() const {
  return std::any_of(scenes_.begin(), scenes_.end(), [](const SceneRun& sc) { return sc.active; });
}

void GroupRun::run(int64_t end, const std::function<void(int64_t)>& progress) {
  step_ = scenes_.front().s->sys.step;
  handle(step_ == end);
  while (step_ < end && any_active()) {
    int64_t next = end;
    for (const SceneRun& sc : scenes_)
      if (sc.active) next = std::min(next, next_event(sc, end));
    if (advance_) advance_(next - step_);
    else backend_.advance(next - step_);
    step_ = next;
    for (SceneRun& sc : scenes_)
      if (sc.active) sc.s->sys.step = step_;
    handle(step_ == end);
    if (progress) progress(step_);
  }
  dumps_.finish();
  if (any_active()) fetch_all();
}

void GroupRun::handle(bool run_end) {
  std::vector<SceneRun*> halted;
  if (!inspect(run_end, halted)) return;
  for (SceneRun& sc : scenes_) {
    Session& s = *sc.s;
    if (!sc.active || s.sys.step == s.last_output_step) continue;
    std::vector<const DumpSpec*> dumps_due;
    for (const DumpSpec& d : s.dumps)
      if (due(s.sys.step, d.every)) dumps_due.push_back(&d);
    dumps_.take(backend_, s.sys, sc.part, dumps_due);
  }
  write_restarts();
  for (SceneRun& sc : scenes_)
    if (sc.active) sc.s->last_output_step = sc.s->sys.step;
  if (halted.empty()) return;
  fetch_all();  // the halted scenes keep the state they halted in
  for (SceneRun* sc : halted) {
    sc->active = false;
    sc->halted = true;
  }
  leave();
}

// The finiteness check and the observations due, in one request to the backend. A non-finite or
// runaway particle fails its scene (the others go on, and are asked again); false when no scene
// is left.
bool GroupRun::inspect(bool run_end, std::vector<SceneRun*>& halted) {
  for (;;) {
    std::vector<Segment> parts;
    const std::vector<Due> who = observations_due(run_end, parts);
    const Backend::Inspection found = backend_.inspect(parts);
    if (found.first_unstable < 0) {
      if (!who.empty()) take_observations(who, found.observations, halted);
      return true;
    }
    fail_unstable(found.first_unstable);
    if (!any_active()) return false;
  }
}

void GroupRun::fail_unstable(int64_t particle) {
  SceneRun* sc = owner_of(particle);
  fetch_all();
  const System& sys = sc->s->sys;
  sc->error = std::make_exception_ptr(UnstableError(
      "step " + std::to_string(sys.step) + ": particle id " + std::to_string(sys.id[particle - sc->part.p0]) +
      " has a non-finite position or velocity, or moved more than the longest spring cutoff in one step: the run"
      " is unstable (time step too large?)"));
  sc->active = false;
  leave();
}

std::vector<GroupRun::Due> GroupRun::observations_due(bool run_end, std::vector<Segment>& parts) const {
  std::vector<Due> who;
  for (SceneRun& sc : scenes_) {
    const Session& s = *sc.s;
    if (!sc.active) continue;
    const bool new_step = s.sys.step != s.last_output_step;
    const bool thermo = s.thermo && new_step && (due(s.sys.step, s.thermo->every()) || run_end);
    const bool halt = s.halt.active && due(s.sys.step, halt_interval(s));
    if (!thermo && !halt) continue;
    who.push_back({&sc, thermo, halt});
    parts.push_back(sc.part);
  }
  return who;
}

void GroupRun::take_observations(const std::vector<Due>& who, const std::vector<Observation>& obs,
                                 std::vector<SceneRun*>& halted) {
  for (size_t k = 0; k < who.size(); ++k) {
    SceneRun& sc = *who[k].sc;
    Session& s = *sc.s;
    const Observation& o = obs[k];
    if (!std::isfinite(o.pe) || !std::isfinite(o.ke)) {
      sc.error = std::make_exception_ptr(UnstableError("step " + std::to_string(s.sys.step) + ": non-finite energy"));
      sc.active = false;
      continue;
    }
    if (who[k].thermo) write_thermo(s, o);
    if (who[k].halt) {
      const real load = load_of(s.sys, o);
      if (load > s.sys.halt_peak) s.sys.halt_peak = load;
      if (s.sys.halt_peak > 0 && load < s.halt.fraction * s.sys.halt_peak) {
        if (!who[k].thermo && s.thermo) write_thermo(s, o);
        halted.push_back(&sc);
      }
    }
  }
  if (std::any_of(who.begin(), who.end(), [](const Due& d) { return !d.sc->active; })) {
    fetch_all();
    leave();
  }
}

void GroupRun::write_restarts() {
  bool fetched = false;
  for (SceneRun& sc : scenes_) {
    System& sys = sc.s->sys;
    const RestartSpec& r = sc.s->restart;
    if (!sc.active || sys.step == sc.s->last_output_step || !due(sys.step, r.every) || sys.step == 0) continue;
    // Dumps in flight read only what a fetch leaves alone (ids, types, a 2D scene's z). A
    // checkpoint is written once every dump before it is on disk: a run resumed from it writes
    // the outputs of its step and later ones, not earlier ones.
    if (!fetched) {
      fetch_all();
      dumps_.finish();
    }
    fetched = true;
    write_restart(sys, sc.s->thermo ? sc.s->thermo->checkpoint() : std::string(), dump_path(r.pattern, sys.step));
  }
}

void GroupRun::fetch_all() {
  backend_.fetch(loaded_);
  for (SceneRun& sc : scenes_)
    if (sc.active) unpack_(sc);
}

void GroupRun::leave() {
  if (any_active() && repack_) repack_(scenes_);
}

int64_t GroupRun::next_event(const SceneRun& sc, int64_t end) const {
  const Session& s = *sc.s;
  const int64_t step = s.sys.step;
  int64_t next = std::min(end, next_multiple(step, kFiniteCheckInterval));
  if (s.thermo) next = std::min(next, next_multiple(step, s.thermo->every()));
  for (const DumpSpec& d : s.dumps) next = std::min(next, next_multiple(step, d.every));
  if (s.restart.every > 0) next = std::min(next, next_multiple(step, s.restart.every));
  if (s.halt.active) next = std::min(next, next_multiple(step, halt_interval(s)));
  return next;
}

SceneRun* GroupRun::owner_of(int64_t particle) {
  for (SceneRun& sc : scenes_)
    if (sc.active && particle >= sc.part.p0 && particle < sc.part.p0 + sc.part.n) return &sc;
  throw Error(kExitDevice, "non-finite particle " + std::to_string(particle) + " outside every active scene");
}

}  // namespace culsm
