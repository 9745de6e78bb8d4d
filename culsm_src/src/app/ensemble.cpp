#include "app/ensemble.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <tuple>

#include "app/group_run.hpp"
#include "io/errors.hpp"
#include "io/tokens.hpp"
#include "model/topology.hpp"

namespace culsm {

struct Ensemble::Scene {
  std::string script;
  Session session;
  std::thread thread;
  enum class State { running, waiting, finished } state = State::running;
  int64_t end = 0;
  int width = 0;  // adjacency width at this `run` (GroupKey), counted by the scene's own thread
  bool released = false;
  std::exception_ptr run_error;
  int code = 0;
  std::string message;
};

namespace {

// Scenes step together only when everything the step loop shares is equal; the adjacency width
// too, since padding slots would add +0.0 terms that can turn a -0.0 force into +0.0.
using GroupKey = std::tuple<int64_t, int64_t, real, real, int, int>;  // step, end, dt, damping, dim, width

template <typename T>
void append(std::vector<T>& to, const std::vector<T>& from) {
  to.insert(to.end(), from.begin(), from.end());
}

}  // namespace

Ensemble::Ensemble(const Options& options, std::vector<std::string> scripts) : options_(options) {
  for (std::string& path : scripts) {
    auto sc = std::make_unique<Scene>();
    sc->script = std::move(path);
    sc->session.options = options;
    sc->session.options.quiet = true;  // hundreds of thermo tables on one stdout say nothing
    sc->session.options.progress = false;
    sc->session.options.script = sc->script;
    sc->session.ensemble = this;
    scenes_.push_back(std::move(sc));
  }
}

Ensemble::~Ensemble() {
  for (auto& sc : scenes_)
    if (sc->thread.joinable()) sc->thread.join();
}

void Ensemble::scene_main(Scene& sc) {
  try {
    std::ifstream in(sc.script);
    if (!in) throw InputError(sc.script + ": cannot open script: " + std::strerror(errno));
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    execute_script(sc.session, lines, sc.script);
  } catch (const Error& e) {
    sc.code = e.code();
    sc.message = e.what();
  } catch (const std::bad_alloc&) {
    sc.code = kExitResource;
    sc.message = "out of host memory";
  }
  std::lock_guard<std::mutex> lock(mu_);
  sc.state = Scene::State::finished;
  cv_.notify_all();
}

void Ensemble::run(Session& s, int64_t end) {
  Scene* sc = nullptr;
  for (auto& c : scenes_)
    if (&c->session == &s) sc = c.get();
  const int width = adjacency_width(s.sys.n(), s.sys.si, s.sys.sj);  // O(springs): here, in parallel
  std::unique_lock<std::mutex> lock(mu_);
  sc->state = Scene::State::waiting;
  sc->end = end;
  sc->width = width;
  sc->released = false;
  cv_.notify_all();
  cv_.wait(lock, [&] { return sc->released; });
  if (sc->run_error) {
    std::exception_ptr e = sc->run_error;
    sc->run_error = nullptr;
    lock.unlock();
    std::rethrow_exception(e);
  }
}

int Ensemble::run() {
  for (auto& sc : scenes_) sc->thread = std::thread([this, s = sc.get()] { scene_main(*s); });
  std::exception_ptr fatal;  // an error of the shared machinery (I/O, GPU): every scene stops
  for (;;) {
    std::vector<Scene*> members;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [&] {
        return std::none_of(scenes_.begin(), scenes_.end(), [](const auto& sc) { return sc->state == Scene::State::running; });
      });
      std::map<GroupKey, std::vector<Scene*>> groups;
      for (auto& sc : scenes_) {
        if (sc->state != Scene::State::waiting) continue;
        const System& sys = sc->session.sys;
        groups[{sys.step, sc->end, sys.dt, sys.damping, sys.dim, sc->width}].push_back(sc.get());
      }
      if (groups.empty()) break;  // every scene finished
      // The largest group first (ties: the one holding the earliest scene); the others wait.
      for (auto& [key, g] : groups)
        if (g.size() > members.size() || (g.size() == members.size() && g.front() < members.front())) members = g;
    }
    if (!fatal) {
      try {
        run_group(members);
      } catch (...) {
        fatal = std::current_exception();
      }
    }
    std::lock_guard<std::mutex> lock(mu_);
    for (Scene* sc : members) {
      if (fatal) sc->run_error = fatal;
      sc->released = true;
      sc->state = Scene::State::running;  // now, not when its thread wakes: the next grouping waits for it
    }
    cv_.notify_all();
  }
  for (auto& sc : scenes_) sc->thread.join();
  int code = 0;
  for (const auto& sc : scenes_) {
    if (sc->code == 0) continue;
    std::fprintf(stderr, "culsm: error: scene %s: %s\n", sc->script.c_str(), sc->message.c_str());
    if (code == 0) code = sc->code;
  }
  return code;
}

void Ensemble::pack(std::vector<SceneRun>& runs) {
  System& u = packed_;
  u = System{};
  u.ptypes.resize(1);
  u.stypes.resize(1);
  u.fix_anchor.assign(1, -1);
  u.fix_origin.assign(1, {0, 0, 0});
  u.forces_valid = true;
  int64_t p0 = 0, s0 = 0;
  bool first = true;
  for (SceneRun& r : runs) {
    if (!r.active) continue;
    const System& sys = r.s->sys;
    if (first) {
      u.dim = sys.dim;
      u.box = sys.box;
      u.step = sys.step;
      u.dt = sys.dt;
      u.damping = sys.damping;
      first = false;
    }
    const int t0 = u.ntypes(), st0 = u.nspring_types();
    r.part = {p0, sys.n(), s0, sys.m(), t0, sys.ntypes()};
    r.spring_offset = s0;
    for (int64_t i = 0; i < sys.n(); ++i) {
      u.id.push_back(p0 + i + 1);
      u.type.push_back(sys.type[i] + t0);
    }
    for (int c = 0; c < 3; ++c) {
      append(u.x[c], sys.x[c]);
      append(u.v[c], sys.v[c]);
      append(u.f[c], sys.f[c]);
    }
    u.forces_valid = u.forces_valid && sys.forces_valid;
    for (int64_t s = 0; s < sys.m(); ++s) {
      u.si.push_back(static_cast<int32_t>(sys.si[s] + p0));
      u.sj.push_back(static_cast<int32_t>(sys.sj[s] + p0));
      u.stype.push_back(sys.stype[s] + st0);
    }
    append(u.k, sys.k);
    append(u.r0, sys.r0);
    append(u.cutoff_code, sys.cutoff_code);
    for (int t = 1; t <= sys.ntypes(); ++t) {
      u.ptypes.push_back(sys.ptypes[t]);
      const int64_t a = t < static_cast<int>(sys.fix_anchor.size()) ? sys.fix_anchor[t] : -1;
      u.fix_anchor.push_back(a >= 0 ? a + p0 : -1);
      u.fix_origin.push_back(t < static_cast<int>(sys.fix_origin.size()) ? sys.fix_origin[t] : std::array<real, 3>{});
    }
    for (int t = 1; t <= sys.nspring_types(); ++t) u.stypes.push_back(sys.stypes[t]);
    p0 += sys.n();
    s0 += sys.m();
  }
  if (p0 > INT32_MAX || s0 > INT32_MAX)
    throw ResourceError("ensemble group of " + std::to_string(p0) + " particles and " + std::to_string(s0) +
                        " springs exceeds the 32-bit indices of the engine");
  if (!backend_) backend_ = choose_backend(options_);
  backend_->load(u);
  backend_->setup({u.dt, u.damping});
}

void Ensemble::run_group(const std::vector<Scene*>& members) {
  std::vector<SceneRun> runs(members.size());
  for (size_t k = 0; k < members.size(); ++k) runs[k].s = &members[k]->session;
  pack(runs);
  if (!options_.quiet) {
    const std::string where = backend_->memory_report();
    if (!where.empty()) std::printf("culsm: %s\n", where.c_str());
  }
  for (SceneRun& r : runs) r.s->provenance = provenance_of(*backend_, r.s->options.precision);
  auto unpack = [&](SceneRun& r) {
    System& sys = r.s->sys;
    const System& u = packed_;
    for (int c = 0; c < sys.dim; ++c) {
      std::copy_n(u.x[c].begin() + r.part.p0, sys.n(), sys.x[c].begin());
      std::copy_n(u.v[c].begin() + r.part.p0, sys.n(), sys.v[c].begin());
      std::copy_n(u.f[c].begin() + r.part.p0, sys.n(), sys.f[c].begin());
    }
    std::copy_n(u.cutoff_code.begin() + r.spring_offset, sys.m(), sys.cutoff_code.begin());
    sys.forces_valid = u.forces_valid;
  };
  const int64_t step0 = runs.front().s->sys.step, end = members.front()->end;
  int64_t particles = 0;
  for (const SceneRun& r : runs) particles += r.s->sys.n();
  const auto t0 = std::chrono::steady_clock::now();
  GroupRun group(*backend_, packed_, runs, dumps_, unpack, [&](std::vector<SceneRun>& rs) { pack(rs); });
  group.run(end);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (size_t k = 0; k < members.size(); ++k) members[k]->run_error = runs[k].error;
  }
  if (!options_.quiet) {
    const double steps = static_cast<double>(end - step0);
    std::printf("Loop time of %.6g s on %s for %lld steps with %zu scenes, %lld particles: %.4g particle-steps/s\n",
                seconds, backend_->describe().c_str(), static_cast<long long>(end - step0), members.size(),
                static_cast<long long>(particles), seconds > 0 ? steps * static_cast<double>(particles) / seconds : 0.0);
  }
}

int run_ensemble(const Options& options, const std::string& list_path) {
  std::ifstream in(list_path);
  if (!in) throw InputError(list_path + ": cannot open ensemble list: " + std::strerror(errno));
  std::vector<std::string> scripts;
  long line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    const auto tok = tokenize(line);
    if (tok.empty()) continue;
    if (tok.size() > 1) throw InputError(list_path, line_no, "one script path per line expected");
    scripts.push_back(tok[0]);
  }
  if (scripts.empty()) throw InputError(list_path, line_no, "the ensemble list names no script");
  Ensemble ensemble(options, std::move(scripts));
  return ensemble.run();
}

}  // namespace culsm
