// The script commands (README.md has the reference). Each command has an arity check used by the
// syntax pass, so a malformed script fails before any step is run or any file is written.
#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

#include "app/session.hpp"
#include "io/data_file.hpp"
#include "io/errors.hpp"
#include "io/restart.hpp"
#include "model/create_bonds.hpp"

namespace culsm {
namespace {

using Args = std::vector<std::string>;

struct Command {
  size_t min_args, max_args;  // after the command word
  const char* usage;
  std::function<void(Session&, const Args&, const Where&)> exec;
};

void need_system(const Session& s, const Where& at, const char* cmd) {
  if (!s.have_system) fail(at, std::string(cmd) + ": no system yet (read_data or read_restart first)");
}

int parse_particle_type(const Session& s, const std::string& tok, const Where& at) {
  const int64_t t = parse_int(tok, at, "particle type");
  if (t < 1 || t > s.sys.ntypes())
    fail(at, "particle type " + tok + " is out of range 1.." + std::to_string(s.sys.ntypes()));
  return static_cast<int>(t);
}

real parse_positive(const std::string& tok, const Where& at, const char* what) {
  const real v = parse_real(tok, at, what);
  if (v <= 0) fail(at, std::string(what) + " must be positive, got " + tok);
  return v;
}

// Writes the parameters of spring type t into its springs from index `first` on (lecs: R0 from
// the current length). keep_broken: the type was defined before, so its springs with code 0
// broke in a run and stay broken (a new `bond` line changes K, R0 and RC, it does not heal).
void apply_spring_type(System& sys, int t, const Where& at, int64_t first = 0, bool keep_broken = false) {
  const SpringType& st = sys.stypes[t];
  if (!st.defined) return;
  for (int64_t s = first; s < sys.m(); ++s) {
    if (sys.stype[s] != t) continue;
    const bool broken = keep_broken && is_broken_for_good(sys.cutoff_code[s]);
    real r0 = st.r0, rc = st.rc;
    if (st.style == SpringStyle::lecs) {
      real r2 = 0;
      for (int c = 0; c < sys.dim; ++c) {
        const real d = sys.x[c][sys.sj[s]] - sys.x[c][sys.si[s]];
        r2 += d * d;
      }
      r0 = std::sqrt(r2);
      if (r0 <= 0) fail(at, "lecs spring between atoms " + std::to_string(sys.id[sys.si[s]]) + " and " +
                                std::to_string(sys.id[sys.sj[s]]) + " has zero initial length");
      rc = r0 * (1 + st.eps_c);
    }
    sys.k[s] = st.k;
    sys.r0[s] = r0;
    sys.cutoff_code[s] = broken ? real(0) : encode_cutoff(st.style, rc);
  }
}

void cmd_read_data(Session& s, const Args& a, const Where& at) {
  if (s.have_system) fail(at, "read_data: a system is already defined");
  try {
    s.sys = read_data_file(a[0]);
  } catch (const InputError& e) {
    // A missing file is reported at the script line that names it.
    if (std::string(e.what()).find(": cannot open") != std::string::npos) fail(at, e.what());
    throw;
  }
  if (s.dim_request == 2) {
    const auto [mn, mx] = std::minmax_element(s.sys.x[2].begin(), s.sys.x[2].end());
    if (*mn != *mx) fail(at, "dimension 2 requested but the particles' z coordinates differ");
  }
  if (s.dim_request != 0) s.sys.dim = s.dim_request;
  s.have_system = true;
  s.touch(true);
}

void cmd_read_restart(Session& s, const Args& a, const Where& at) {
  if (s.have_system) fail(at, "read_restart: a system is already defined");
  Checkpoint cp;
  try {
    cp = read_restart(a[0]);
  } catch (const InputError& e) {
    fail(at, e.what());
  }
  s.sys = std::move(cp.sys);
  s.have_system = true;
  s.from_restart = true;
  s.touch(false);
  s.carried_thermo = CarriedThermo{std::move(cp.thermo_csv), a[0], s.sys.step};
  if (s.thermo) s.thermo->continue_from(*s.carried_thermo);
}

void cmd_dimension(Session& s, const Args& a, const Where& at) {
  s.end_predictor();
  const int64_t d = parse_int(a[0], at, "dimension");
  if (d != 2 && d != 3) fail(at, "dimension must be 2 or 3");
  if (!s.have_system) {
    s.dim_request = static_cast<int>(d);
    return;
  }
  if (d == 2) {
    const auto [mn, mx] = std::minmax_element(s.sys.x[2].begin(), s.sys.x[2].end());
    if (*mn != *mx) fail(at, "dimension 2 requested but the particles' z coordinates differ");
  }
  s.sys.dim = static_cast<int>(d);
  s.touch(true);
}

void cmd_mass(Session& s, const Args& a, const Where& at) {
  need_system(s, at, "mass");
  const int t = parse_particle_type(s, a[0], at);
  s.sys.ptypes[t].mass = parse_positive(a[1], at, "mass");
  s.sys.ptypes[t].mass_set = true;
  s.touch(false);
}

void cmd_bond(Session& s, const Args& a, const Where& at) {
  need_system(s, at, "bond");
  s.end_predictor();
  if (s.from_restart) fail(at, "bond: spring parameters come from the checkpoint and cannot be changed");
  const int64_t t = parse_int(a[0], at, "spring type");
  if (t < 1 || t > 1'000'000) fail(at, "spring type " + a[0] + " is out of range");
  if (t > s.sys.nspring_types()) s.sys.stypes.resize(static_cast<size_t>(t) + 1);
  const bool redefined = s.sys.stypes[t].defined;
  SpringType st;
  st.defined = true;
  const std::string& style = a[1];
  if (style == "leb" || style == "cut") {
    if (a.size() != 5) fail(at, "usage: bond TYPE " + style + " K R0 RC");
    st.style = style == "leb" ? SpringStyle::leb : SpringStyle::cut;
    st.k = parse_positive(a[2], at, "K");
    st.r0 = parse_positive(a[3], at, "R0");
    st.rc = parse_real(a[4], at, "RC");
    if (st.rc <= st.r0) fail(at, "RC (" + a[4] + ") must be larger than R0 (" + a[3] + ")");
  } else if (style == "lecs") {
    if (a.size() != 4) fail(at, "usage: bond TYPE lecs K EPSC");
    st.style = SpringStyle::lecs;
    st.k = parse_positive(a[2], at, "K");
    st.eps_c = parse_positive(a[3], at, "EPSC");
  } else {
    fail(at, "unknown spring style '" + style + "' (leb, lecs or cut)");
  }
  s.sys.stypes[t] = st;
  apply_spring_type(s.sys, static_cast<int>(t), at, 0, redefined);
  s.touch(true);
}

void cmd_create_bonds(Session& s, const Args& a, const Where& at) {
  need_system(s, at, "create_bonds");
  s.end_predictor();
  if (s.from_restart) fail(at, "create_bonds: the topology comes from the checkpoint and cannot be changed");
  const int ti = parse_particle_type(s, a[0], at), tj = parse_particle_type(s, a[1], at);
  const int64_t bt = parse_int(a[2], at, "spring type");
  if (bt < 1 || bt > 1'000'000) fail(at, "spring type " + a[2] + " is out of range");
  const real rmin = parse_real(a[3], at, "RMIN"), rmax = parse_positive(a[4], at, "RMAX");
  if (rmin < 0 || rmin > rmax) fail(at, "need 0 <= RMIN <= RMAX");
  if (bt > s.sys.nspring_types()) s.sys.stypes.resize(static_cast<size_t>(bt) + 1);
  const int64_t existing = s.sys.m();
  try {
    create_bonds(s.sys, ti, tj, static_cast<int>(bt), rmin, rmax);
  } catch (const std::invalid_argument& e) {
    fail(at, std::string("create_bonds: ") + e.what());
  }
  apply_spring_type(s.sys, static_cast<int>(bt), at, existing);  // the new springs only
  s.touch(true);
}

void cmd_fix(Session& s, const Args& a, const Where& at) {
  need_system(s, at, "fix");
  s.end_predictor();
  const int t = parse_particle_type(s, a[0], at);
  ParticleType& pt = s.sys.ptypes[t];
  for (int c = 0; c < 3; ++c) {
    pt.fixed[c] = a[1 + c] != "NULL";
    pt.v_fixed[c] = pt.fixed[c] ? parse_real(a[1 + c], at, "velocity") : real(0);
  }
  if (s.sys.dim == 2 && pt.fixed[2] && pt.v_fixed[2] != 0) fail(at, "fix: VZ must be 0 or NULL in 2D");
  if (s.sys.dim == 2) pt.fixed[2] = false;
  // The displacement thermo reports is measured from where the type was when it was first fixed,
  // so a loading reversal (a second `fix` of the same type) does not reset it.
  if (!pt.is_fixed()) {
    s.sys.fix_anchor[t] = -1;
  } else if (s.sys.fix_anchor[t] < 0) {
    const auto it = std::find(s.sys.type.begin(), s.sys.type.end(), t);
    if (it == s.sys.type.end()) fail(at, "fix: there are no particles of type " + a[0]);
    const int64_t anchor = it - s.sys.type.begin();
    s.sys.fix_anchor[t] = anchor;
    for (int c = 0; c < 3; ++c) s.sys.fix_origin[t][c] = s.sys.x[c][anchor];
  }
  s.touch(false);
}

void cmd_damp(Session& s, const Args& a, const Where& at) {
  need_system(s, at, "damp");
  const real g = parse_real(a[0], at, "GAMMA");
  if (g < 0) fail(at, "damping GAMMA must be >= 0");
  s.sys.damping = g;
  s.touch(true);
}

void cmd_dump(Session& s, const Args& a, const Where& at) {
  DumpSpec spec;
  spec.pattern = a[0];
  spec.every = parse_int(a[1], at, "dump interval");
  if (spec.every <= 0) fail(at, "dump interval must be positive");
  if (a.size() == 2) {
    spec.columns = {DumpColumn::id, DumpColumn::type, DumpColumn::x, DumpColumn::y,
                    DumpColumn::z,  DumpColumn::vx,   DumpColumn::vy, DumpColumn::vz};
  }
  for (size_t k = 2; k < a.size(); ++k) {
    DumpColumn c;
    if (!parse_dump_column(a[k], c)) fail(at, "unknown dump column '" + a[k] + "'");
    if (std::find(spec.columns.begin(), spec.columns.end(), c) != spec.columns.end())
      fail(at, "dump column '" + a[k] + "' given twice");
    spec.columns.push_back(c);
  }
  s.dumps.push_back(spec);
}

void cmd_thermo(Session& s, const Args& a, const Where& at) {
  const int64_t every = parse_int(a[0], at, "thermo interval");
  if (every <= 0) fail(at, "thermo interval must be positive");
  if (s.thermo) s.thermo->finish();
  s.thermo = std::make_unique<ThermoWriter>(every, a.size() > 1 ? a[1] : std::string(), s.options.quiet);
  // After read_restart the CSV continues the one the checkpoint carries.
  if (s.carried_thermo) s.thermo->continue_from(*s.carried_thermo);
}

void cmd_halt(Session& s, const Args& a, const Where& at) {
  if (a[0] != "failure") fail(at, "usage: halt failure FRACTION");
  const real f = parse_real(a[1], at, "FRACTION");
  if (f <= 0 || f >= 1) fail(at, "halt FRACTION must be between 0 and 1");
  s.halt = {true, f};
}

void cmd_run(Session& s, const Args& a, const Where& at) {
  need_system(s, at, "run");
  const real dt = parse_positive(a[0], at, "DT");
  const int64_t n = parse_int(a[1], at, "step count");
  if (n < 0) fail(at, "step count must be >= 0");
  if (a.size() == 3 && a[2] != "upto") fail(at, "usage: run DT N [upto]");
  run_command(s, dt, n, a.size() == 3, at);
}

void cmd_min_modify(Session& s, const Args& a, const Where& at) {
  if (a.size() % 2 != 0) fail(at, "usage: min_modify KEYWORD VALUE [KEYWORD VALUE ...]");
  FireParams& f = s.minimize.fire;
  auto yes_no = [&](const std::string& v, const std::string& key) {
    if (v != "yes" && v != "no") fail(at, "min_modify " + key + ": yes or no, got '" + v + "'");
    return v == "yes";
  };
  for (size_t k = 0; k < a.size(); k += 2) {
    const std::string& key = a[k];
    const std::string& v = a[k + 1];
    if (key == "break") {
      if (v != "one" && v != "all") fail(at, "min_modify break: one or all, got '" + v + "'");
      s.minimize.policy = v == "one" ? BreakPolicy::one : BreakPolicy::all;
    } else if (key == "dt") {
      f.dt = parse_positive(v, at, "dt");
    } else if (key == "dmax") {
      f.dmax = parse_positive(v, at, "dmax");
    } else if (key == "delaystep") {
      f.delaystep = parse_int(v, at, "delaystep");
      if (f.delaystep < 0) fail(at, "min_modify delaystep must be >= 0");
    } else if (key == "dtgrow") {
      f.dtgrow = parse_real(v, at, "dtgrow");
      if (!(f.dtgrow >= 1)) fail(at, "min_modify dtgrow must be >= 1");
    } else if (key == "dtshrink") {
      f.dtshrink = parse_positive(v, at, "dtshrink");
      if (!(f.dtshrink <= 1)) fail(at, "min_modify dtshrink must be in (0, 1]");
    } else if (key == "alpha0") {
      f.alpha0 = parse_real(v, at, "alpha0");
      if (!(f.alpha0 >= 0 && f.alpha0 <= 1)) fail(at, "min_modify alpha0 must be in [0, 1]");
    } else if (key == "alphashrink") {
      f.alphashrink = parse_positive(v, at, "alphashrink");
      if (!(f.alphashrink <= 1)) fail(at, "min_modify alphashrink must be in (0, 1]");
    } else if (key == "tmax") {
      f.tmax = parse_positive(v, at, "tmax");
    } else if (key == "tmin") {
      f.tmin = parse_positive(v, at, "tmin");
    } else if (key == "halfstepback") {
      f.halfstepback = yes_no(v, key);
    } else if (key == "initialdelay") {
      f.initialdelay = yes_no(v, key);
    } else if (key == "vdfmax") {
      f.vdfmax = parse_int(v, at, "vdfmax");
      if (f.vdfmax < 0) fail(at, "min_modify vdfmax must be >= 0 (0: no limit)");
    } else {
      fail(at, "min_modify: unknown keyword '" + key +
                   "' (break, dt, dmax, delaystep, dtgrow, dtshrink, alpha0, alphashrink, tmax, tmin, halfstepback, "
                   "initialdelay, vdfmax)");
    }
  }
  if (f.tmax < f.tmin) fail(at, "min_modify: tmax must not be below tmin");
}

void cmd_minimize(Session& s, const Args& a, const Where& at) {
  need_system(s, at, "minimize");
  const real ftol = parse_real(a[0], at, "FTOL");
  const int64_t maxiter = parse_int(a[1], at, "MAXITER");
  const real etol = a.size() > 2 ? parse_real(a[2], at, "ETOL") : real(0);
  minimize_command(s, ftol, maxiter, etol, at);
}

void cmd_quasistatic(Session& s, const Args& a, const Where& at) {
  need_system(s, at, "quasistatic");
  const bool upto = a.back() == "upto";
  const size_t nums = a.size() - (upto ? 1 : 0);
  if (nums < 4 || nums > 5) fail(at, "usage: quasistatic DLOAD N FTOL MAXITER [ETOL] [upto]");
  const real dload = parse_positive(a[0], at, "DLOAD");
  const int64_t n = parse_int(a[1], at, "increment count");
  if (n < 0) fail(at, "increment count must be >= 0");
  const real ftol = parse_real(a[2], at, "FTOL");
  const int64_t maxiter = parse_int(a[3], at, "MAXITER");
  const real etol = nums == 5 ? parse_real(a[4], at, "ETOL") : real(0);
  quasistatic_command(s, dload, n, ftol, maxiter, etol, upto, at);
}

void cmd_write_data(Session& s, const Args& a, const Where& at) {
  need_system(s, at, "write_data");
  write_data_file(s.sys, a[0], "culsm write_data at step " + std::to_string(s.sys.step));
}

void cmd_restart(Session& s, const Args& a, const Where& at) {
  s.restart.pattern = a[0];
  s.restart.every = parse_int(a[1], at, "restart interval");
  if (s.restart.every < 0) fail(at, "restart interval must be >= 0 (0 disables)");
}

const std::map<std::string, Command>& command_table() {
  static const std::map<std::string, Command> table = {
      {"read_data", {1, 1, "read_data FILE", cmd_read_data}},
      {"read_restart", {1, 1, "read_restart FILE", cmd_read_restart}},
      {"dimension", {1, 1, "dimension 2|3", cmd_dimension}},
      {"mass", {2, 2, "mass TYPE M", cmd_mass}},
      {"bond", {4, 5, "bond TYPE leb|cut K R0 RC, or bond TYPE lecs K EPSC", cmd_bond}},
      {"create_bonds", {5, 5, "create_bonds TYPE_I TYPE_J BOND_TYPE RMIN RMAX", cmd_create_bonds}},
      {"fix", {4, 4, "fix TYPE VX VY VZ", cmd_fix}},
      {"damp", {1, 1, "damp GAMMA", cmd_damp}},
      {"dump", {2, 16, "dump PATTERN N [columns...]", cmd_dump}},
      {"thermo", {1, 2, "thermo N [FILE]", cmd_thermo}},
      {"halt", {2, 2, "halt failure FRACTION", cmd_halt}},
      {"run", {2, 3, "run DT N [upto]", cmd_run}},
      {"min_modify", {2, 26, "min_modify KEYWORD VALUE [KEYWORD VALUE ...]", cmd_min_modify}},
      {"minimize", {2, 3, "minimize FTOL MAXITER [ETOL]", cmd_minimize}},
      {"quasistatic", {4, 6, "quasistatic DLOAD N FTOL MAXITER [ETOL] [upto]", cmd_quasistatic}},
      {"write_data", {1, 1, "write_data FILE", cmd_write_data}},
      {"restart", {2, 2, "restart FILE N", cmd_restart}},
  };
  return table;
}

}  // namespace

void execute_script(Session& session, const std::vector<std::string>& lines, const std::string& name) {
  const auto& table = command_table();
  // Syntax pass: command names and argument counts of every line.
  for (size_t k = 0; k < lines.size(); ++k) {
    const auto tok = tokenize(lines[k]);
    if (tok.empty()) continue;
    const Where at{name, static_cast<long>(k + 1)};
    const auto it = table.find(tok[0]);
    if (it == table.end()) fail(at, "unknown command '" + tok[0] + "'");
    const size_t nargs = tok.size() - 1;
    if (nargs < it->second.min_args || nargs > it->second.max_args) fail(at, std::string("usage: ") + it->second.usage);
  }
  for (size_t k = 0; k < lines.size(); ++k) {
    auto tok = tokenize(lines[k]);
    if (tok.empty()) continue;
    const Where at{name, static_cast<long>(k + 1)};
    const Args args(tok.begin() + 1, tok.end());
    table.at(tok[0]).exec(session, args, at);
  }
  if (session.thermo) session.thermo->finish();
}

}  // namespace culsm
