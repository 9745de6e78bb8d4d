#include "backend/backend.hpp"

namespace culsm {
namespace {

// Ordinary heap memory: what every backend without a faster kind of host memory copies into.
class HeapBuffer final : public HostBuffer {
 public:
  explicit HeapBuffer(size_t count) : store_(count) {
    data_ = store_.data();
    size_ = count;
  }

 private:
  std::vector<real> store_;
};

}  // namespace

std::unique_ptr<HostBuffer> Backend::host_buffer(size_t count) { return std::make_unique<HeapBuffer>(count); }

Backend::Inspection Backend::inspect(const std::vector<Segment>& parts) {
  Inspection r;
  r.first_unstable = first_unstable();
  if (r.first_unstable < 0 && !parts.empty()) r.observations = observe(parts);
  return r;
}

}  // namespace culsm
