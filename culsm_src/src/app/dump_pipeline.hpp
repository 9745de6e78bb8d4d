// Dumps written while the run goes on. At a dump step the backend enqueues a copy of positions
// and velocities into a free frame (page-locked host memory on CUDA, so the copy is asynchronous
// and the next batch of steps starts at once); writer threads wait for the copy, format the text
// and write the files. Files take their final names in the order the dumps were taken, so a
// pattern without %d always ends holding the last step, and the first failure (by step) stops
// the run. The frames bound the memory in flight: a dump waits for a free one.
#pragma once

#include <array>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "backend/backend.hpp"
#include "io/dump.hpp"

namespace culsm {

class DumpPipeline {
 public:
  DumpPipeline() = default;
  DumpPipeline(const DumpPipeline&) = delete;
  DumpPipeline& operator=(const DumpPipeline&) = delete;
  ~DumpPipeline();  // writes what was taken, then stops the writers; errors are dropped here

  // Takes the dumps `due` of the scene `sys` at sys.step, whose particles are `part` of what the
  // backend holds (the stress, when one of them wants it, is computed now). Throws the error of
  // an earlier dump, if one failed.
  void take(Backend& backend, const System& sys, const Segment& part, const std::vector<const DumpSpec*>& due);
  // Waits until every dump taken so far is written; throws the first error.
  void finish();

 private:
  struct Frame {
    std::unique_ptr<HostBuffer> motion;
    std::unique_ptr<PendingCopy> copy;
    std::array<std::vector<real>, 6> stress;
    std::vector<const DumpSpec*> specs;
    const System* sys = nullptr;
    int64_t step = 0;
    uint64_t seq = 0;  // order taken = order committed
  };

  void start(size_t frame_reals);
  void work();
  void write(Frame& frame);
  void rethrow_locked(std::unique_lock<std::mutex>& lock);

  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<std::unique_ptr<Frame>> frames_;  // all frames, owned here
  std::vector<Frame*> free_;
  std::deque<Frame*> queue_;
  std::vector<std::thread> writers_;
  uint64_t taken_ = 0;      // frames handed to the writers
  uint64_t committed_ = 0;  // frames whose files have their final names (or failed)
  bool stop_ = false;
  std::exception_ptr error_;
  int64_t error_step_ = 0;
};

}  // namespace culsm
