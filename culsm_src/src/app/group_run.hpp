// The time loop over the scenes that share one backend: a scene alone (`run` in a script), or a
// packed group of an ensemble (app/ensemble.cpp). The backend advances in batches that end exactly
// at the next step where some scene needs something (thermo, dump, checkpoint, halt check,
// finiteness check), so the GPU runs batches without host synchronisation and output costs only
// what was asked for. Each scene's outputs depend only on that scene: packing changes no bit.
#pragma once

#include <exception>
#include <functional>
#include <vector>

#include "app/dump_pipeline.hpp"
#include "app/session.hpp"

namespace culsm {

// One scene of a run: its session and where its particles, springs and types sit in the system
// the backend holds.
struct SceneRun {
  Session* s = nullptr;
  Segment part;
  int64_t spring_offset = 0;  // first spring of the scene in the loaded System's spring order
  bool active = true;         // still stepping: not halted, not failed
  bool halted = false;
  std::exception_ptr error;   // why it stopped, when it failed
};

class GroupRun {
 public:
  // Copies a scene's part of the loaded system (just fetched) into the scene's own System; a
  // no-op when the scene is the loaded system.
  using Unpack = std::function<void(SceneRun&)>;
  // Reloads the backend with the scenes still active (after one stopped early); not needed for
  // a scene alone.
  using Repack = std::function<void(std::vector<SceneRun>&)>;

  GroupRun(Backend& backend, System& loaded, std::vector<SceneRun>& scenes, DumpPipeline& dumps, Unpack unpack,
           Repack repack);
  // Steps every scene to `end` (or its halt or failure); afterwards each scene's System holds its
  // final state and its dumps are on disk. `progress` is told the step after every batch.
  void run(int64_t end, const std::function<void(int64_t)>& progress = {});
  // What advances the state by a number of steps between events: the backend's time steps by
  // default, load increments for `quasistatic` (app/quasistatic.cpp).
  void set_advance(std::function<void(int64_t)> advance) { advance_ = std::move(advance); }

 private:
  bool any_active() const;
  struct Due {  // a scene's observation at this step: for thermo, for the halt check, or both
    SceneRun* sc;
    bool thermo, halt;
  };
  void handle(bool run_end);
  bool inspect(bool run_end, std::vector<SceneRun*>& halted);
  std::vector<Due> observations_due(bool run_end, std::vector<Segment>& parts) const;
  void fail_unstable(int64_t particle);
  void take_observations(const std::vector<Due>& who, const std::vector<Observation>& obs,
                         std::vector<SceneRun*>& halted);
  void write_restarts();
  void fetch_all();
  void leave();  // scenes went inactive: reload what is left
  int64_t next_event(const SceneRun& sc, int64_t end) const;
  SceneRun* owner_of(int64_t particle);

  Backend& backend_;
  System& loaded_;
  std::vector<SceneRun>& scenes_;
  DumpPipeline& dumps_;
  Unpack unpack_;
  Repack repack_;
  std::function<void(int64_t)> advance_;
  int64_t step_ = 0;
};

}  // namespace culsm
