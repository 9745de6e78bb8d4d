// The state of one script execution: the system, the backend and the outputs requested so far.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "backend/backend.hpp"
#include "io/dump.hpp"
#include "io/thermo.hpp"
#include "io/tokens.hpp"
#include "model/system.hpp"

namespace culsm {

enum class BackendChoice { automatic, cpu, cuda };
class Ensemble;

struct Options {
  BackendChoice backend = BackendChoice::automatic;
  int threads = 0;  // 0: OpenMP default
  StepChoice step = StepChoice::automatic;
  Precision precision = Precision::float64;
  int lanes = 0;          // --lanes: threads per particle of the CUDA resident step (0: auto)
  bool quiet = false;
  bool progress = false;  // forced on; otherwise only when stderr is a terminal
  std::string script;     // empty: standard input
  std::string ensemble;   // --ensemble LIST
};

struct RestartSpec {
  std::string pattern;
  int64_t every = 0;
};

struct HaltSpec {
  bool active = false;
  real fraction = 0;
};

// `min_modify`: FIRE's parameters (dt and dmax 0: derived from the scene, app/quasistatic.cpp) and
// the breaking policy of `quasistatic`.
struct MinimizeSettings {
  FireParams fire{};
  BreakPolicy policy = BreakPolicy::one;
};

struct Session {
  Options options;
  std::string provenance;  // "culsm VERSION commit SHA backend B threads N precision float64", set with the backend
  System sys;
  bool have_system = false;
  bool from_restart = false;
  int dim_request = 0;  // `dimension` before read_data
  std::unique_ptr<Backend> backend;
  bool backend_current = false;  // the backend holds exactly sys
  std::vector<DumpSpec> dumps;
  std::unique_ptr<ThermoWriter> thermo;
  std::optional<CarriedThermo> carried_thermo;  // from read_restart, for the next `thermo FILE`
  RestartSpec restart;
  HaltSpec halt;
  MinimizeSettings minimize;
  bool quasistatic = false;  // a `quasistatic` command is running: its thermo rows carry sys.qs_tally
  int64_t last_output_step = -1;  // step whose outputs were written (no duplicates at run start)
  Ensemble* ensemble = nullptr;   // set when the script is one scene of `culsm --ensemble`

  // Commands that change the loading or the model end the quasi-static predictor's trend
  // (System::x_prev); the backend reloads without it.
  void end_predictor() {
    if (sys.x_prev[0].empty()) return;
    for (auto& a : sys.x_prev) a.clear();
    backend_current = false;
  }

  // Host state changed: the backend must reload before the next run.
  void touch(bool forces_changed) {
    backend_current = false;
    if (forces_changed) sys.forces_valid = false;
  }
};

// Executes a whole script: a syntax check of every line first, then the commands in order.
void execute_script(Session& session, const std::vector<std::string>& lines, const std::string& name);

// Every used particle type has a mass and every used spring type a `bond` line (app/run.cpp).
void check_ready(const System& sys, const Where& at);

// `run DT N [upto]` (app/run.cpp).
void run_command(Session& session, real dt, int64_t nsteps, bool upto, const Where& at);

// `minimize FTOL MAXITER [ETOL]` and `quasistatic DLOAD N FTOL MAXITER [ETOL] [upto]`
// (app/quasistatic.cpp).
void minimize_command(Session& session, real ftol, int64_t maxiter, real etol, const Where& at);
void quasistatic_command(Session& session, real dload, int64_t n, real ftol, int64_t maxiter, real etol, bool upto,
                         const Where& at);

// The backend the options ask for (app/run.cpp), and the provenance line of outputs made on it.
std::unique_ptr<Backend> choose_backend(const Options& opt);
std::string provenance_of(const Backend& backend, Precision precision);

}  // namespace culsm
