// Output files that appear complete or not at all: text goes to "PATH.tmp-PID-N" and is renamed to
// PATH by commit(); a file that is never committed (error, exception) is removed. Numbers are
// written in the shortest form that reads back to the same double (std::to_chars).
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

#include "physics/precision.hpp"

namespace culsm {

class AtomicFile {
 public:
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  AtomicFile& operator<<(std::string_view s);
  AtomicFile& operator<<(char c);
  AtomicFile& operator<<(real v);
  AtomicFile& operator<<(int64_t v);
  AtomicFile& operator<<(int32_t v) { return *this << static_cast<int64_t>(v); }

  // Raw bytes (binary checkpoints).
  void write_bytes(const void* data, size_t bytes);
  // Writes buffered text through (for files read while they grow, e.g. thermo).
  void flush();
  // The bytes written so far (read back from the temporary file).
  std::string contents();
  // Makes the bytes written so far appear under the final path (a copy, renamed into place, so
  // the final path never holds a partial line) while writing goes on: for files that grow over
  // a run and must survive its being killed (thermo at each checkpoint).
  void publish();
  // Flushes, closes and renames to the final path; throws IoError on any failure.
  void commit();
  const std::string& path() const { return path_; }

 private:
  void drain();
  // A write failed: the temporary's end is unknown, so nothing more is written, published or
  // committed (each throws the first error again).
  [[noreturn]] void failed(int err);
  std::string path_, tmp_;
  std::FILE* fp_ = nullptr;
  std::string buf_;
  bool committed_ = false;
  int write_error_ = 0;
};

// The shortest round-trip decimal form of v.
std::string format_real(real v);

}  // namespace culsm
