// A one-line progress bar with steps/s and ETA on stderr.
#pragma once

#include <chrono>
#include <cstdint>

namespace culsm {

class Progress {
 public:
  Progress(bool enabled, int64_t first_step, int64_t last_step);
  void update(int64_t step);
  void finish(int64_t step);

 private:
  bool enabled_;
  int64_t first_, last_;
  std::chrono::steady_clock::time_point start_, last_print_;
};

}  // namespace culsm
