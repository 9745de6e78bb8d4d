#include "app/progress.hpp"

#include <cstdio>

namespace culsm {

Progress::Progress(bool enabled, int64_t first_step, int64_t last_step)
    : enabled_(enabled && last_step > first_step), first_(first_step), last_(last_step),
      start_(std::chrono::steady_clock::now()), last_print_(start_) {}

void Progress::update(int64_t step) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (step < last_ && now - last_print_ < std::chrono::milliseconds(200)) return;
  last_print_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double done = static_cast<double>(step - first_);
  const double frac = done / static_cast<double>(last_ - first_);
  const double rate = elapsed > 0 ? done / elapsed : 0;
  const double eta = rate > 0 ? static_cast<double>(last_ - step) / rate : 0;
  constexpr int kWidth = 30;
  char bar[kWidth + 1];
  for (int k = 0; k < kWidth; ++k) bar[k] = k < static_cast<int>(frac * kWidth) ? '#' : '.';
  bar[kWidth] = '\0';
  std::fprintf(stderr, "\r[%s] %5.1f%%  step %lld  %.3g steps/s  ETA %.0f s ", bar, 100 * frac,
               static_cast<long long>(step), rate, eta);
  std::fflush(stderr);
}

void Progress::finish(int64_t step) {
  if (!enabled_) return;
  update(step);
  std::fputc('\n', stderr);
}

}  // namespace culsm
