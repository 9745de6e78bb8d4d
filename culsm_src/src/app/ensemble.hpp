// `culsm --ensemble LIST`: many independent scenes in one process on one backend, for parameter
// sweeps and machine-learning data sets. Each scene is an ordinary script run by its own thread
// up to each `run`; scenes waiting at compatible runs (same step, end step, DT, damping,
// dimension and adjacency width) are packed into one system (particles, springs and types
// concatenated, no spring between scenes) and stepped together on the GPU, each with its own
// thermo, dumps, checkpoints and halt. Every scene's outputs are bitwise those of running it
// alone: the per-particle arithmetic is the same, and energies are reduced per scene in blocks
// counted from the scene's start (backend.hpp, Segment). A scene that fails (bad input,
// instability) is reported and the others go on.
#pragma once

#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "app/dump_pipeline.hpp"
#include "app/session.hpp"

namespace culsm {

struct SceneRun;

class Ensemble {
 public:
  Ensemble(const Options& options, std::vector<std::string> scripts);
  ~Ensemble();
  Ensemble(const Ensemble&) = delete;
  Ensemble& operator=(const Ensemble&) = delete;

  // Runs every scene to its end. Failures are printed in list order; returns the exit code of the
  // first failed scene, 0 when all succeeded.
  int run();
  // A scene's `run` (called from its thread): returns once its part of a packed run has finished,
  // throwing what stopped it early.
  void run(Session& s, int64_t end);

 private:
  struct Scene;
  struct Key;
  void scene_main(Scene& sc);
  void run_group(const std::vector<Scene*>& members);
  void pack(std::vector<SceneRun>& runs);

  Options options_;
  std::vector<std::unique_ptr<Scene>> scenes_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::unique_ptr<Backend> backend_;
  System packed_;
  DumpPipeline dumps_;
};

// Reads LIST (one script path per line, '#' comments) and runs the ensemble; returns the exit code.
int run_ensemble(const Options& options, const std::string& list_path);

}  // namespace culsm
