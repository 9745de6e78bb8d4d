#include "app/dump_pipeline.hpp"

#include <algorithm>

#include "io/atomic_file.hpp"

namespace culsm {
namespace {
// Writer threads: formatting shortest round-trip decimals runs at ~200 MB/s per core (a 47k
// particle dump of id type x y vx vy, 3.3 MB, costs 17-18 ms of CPU: bench/bench_dump.py), far
// slower than a GPU produces states, so several dumps are formatted at once. The thread driving
// the backend keeps a core.
int writer_count() {
  const unsigned hw = std::thread::hardware_concurrency();
  return static_cast<int>(std::clamp(hw > 1 ? hw - 1 : 1u, 1u, 8u));
}
// Host memory for frames in flight (page-locked on CUDA, which the OS cannot swap out).
constexpr size_t kFrameBudgetBytes = size_t(2) << 30;
}  // namespace

DumpPipeline::~DumpPipeline() {
  try {
    finish();
  } catch (...) {  // already unwinding from the run's own error, or the run ignored finish()
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  for (std::thread& t : writers_) t.join();
}

void DumpPipeline::start(size_t frame_reals) {
  const int writers = writer_count();
  const size_t bytes = std::max<size_t>(1, frame_reals * sizeof(real));
  const size_t nframes = std::clamp<size_t>(kFrameBudgetBytes / bytes, 1, static_cast<size_t>(writers) + 1);
  for (size_t k = 0; k < nframes; ++k) frames_.push_back(std::make_unique<Frame>());
  for (auto& f : frames_) free_.push_back(f.get());
  for (int k = 0; k < writers; ++k) writers_.emplace_back([this] { work(); });
}

void DumpPipeline::take(Backend& backend, const System& sys, const Segment& part,
                        const std::vector<const DumpSpec*>& due) {
  if (due.empty()) return;
  const size_t reals = 2 * static_cast<size_t>(sys.dim) * static_cast<size_t>(sys.n());
  if (writers_.empty()) start(reals);
  Frame* frame = nullptr;
  {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [&] { return !free_.empty() || error_; });
    rethrow_locked(lock);
    frame = free_.back();
    free_.pop_back();
  }
  if (!frame->motion || frame->motion->size() != reals) frame->motion = backend.host_buffer(reals);
  frame->copy = backend.copy_motion(frame->motion->data(), part);
  const bool stress = std::any_of(due.begin(), due.end(), [](const DumpSpec* d) { return d->needs_stress(); });
  if (stress) backend.stress(frame->stress, part);
  frame->specs = due;
  frame->sys = &sys;
  frame->step = sys.step;
  {
    std::lock_guard<std::mutex> lock(mu_);
    frame->seq = taken_++;
    queue_.push_back(frame);
  }
  cv_.notify_all();
}

void DumpPipeline::finish() {
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait(lock, [&] { return committed_ == taken_; });
  rethrow_locked(lock);
}

void DumpPipeline::rethrow_locked(std::unique_lock<std::mutex>& lock) {
  if (!error_) return;
  std::exception_ptr e = error_;
  error_ = nullptr;
  lock.unlock();
  std::rethrow_exception(e);
}

void DumpPipeline::work() {
  for (;;) {
    Frame* frame = nullptr;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [&] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stop_ with nothing left
      frame = queue_.front();
      queue_.pop_front();
    }
    write(*frame);
    {
      std::lock_guard<std::mutex> lock(mu_);
      free_.push_back(frame);
    }
    cv_.notify_all();
  }
}

void DumpPipeline::write(Frame& frame) {
  std::exception_ptr failure;
  std::vector<std::unique_ptr<AtomicFile>> files;
  try {
    frame.copy->wait();
    const DumpFrame view{frame.step, frame.sys, frame.motion->data(), &frame.stress};
    for (const DumpSpec* spec : frame.specs) {
      files.push_back(std::make_unique<AtomicFile>(dump_path(spec->pattern, frame.step)));
      format_dump(*spec, view, *files.back());
    }
  } catch (...) {
    failure = std::current_exception();
  }
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait(lock, [&] { return committed_ == frame.seq; });  // commit in the order taken
  if (!failure) {
    try {
      for (auto& f : files) f->commit();
    } catch (...) {
      failure = std::current_exception();
    }
  }
  if (failure && (!error_ || frame.step < error_step_)) {
    error_ = failure;
    error_step_ = frame.step;
  }
  ++committed_;
  lock.unlock();
  cv_.notify_all();
}

}  // namespace culsm
