#include "io/atomic_file.hpp"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <memory>

#include "io/errors.hpp"

namespace culsm {
namespace {
constexpr size_t kBufferBytes = 1 << 20;

[[noreturn]] void io_fail(const std::string& what, const std::string& path, int err) {
  throw IoError(path + ": " + what + ": " + std::strerror(err));
}
}  // namespace

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  // Unique per process and per file, so concurrent writers of one path (two processes, or two
  // dumps of one pattern in flight) never share a temporary.
  static std::atomic<uint64_t> serial{0};
  tmp_ = path_ + ".tmp-" + std::to_string(static_cast<long>(::getpid())) + "-" + std::to_string(serial++);
  fp_ = std::fopen(tmp_.c_str(), "wb");
  if (!fp_) io_fail("cannot create", path_, errno);
  buf_.reserve(kBufferBytes + 4096);
}

AtomicFile::~AtomicFile() {
  if (fp_) std::fclose(fp_);
  if (!committed_) std::remove(tmp_.c_str());
}

void AtomicFile::failed(int err) {
  write_error_ = err;
  io_fail("write failed", path_, err);
}

void AtomicFile::drain() {
  if (write_error_ != 0) io_fail("write failed", path_, write_error_);
  if (buf_.empty()) return;
  if (std::fwrite(buf_.data(), 1, buf_.size(), fp_) != buf_.size()) failed(errno);
  buf_.clear();
}

AtomicFile& AtomicFile::operator<<(std::string_view s) {
  buf_.append(s);
  if (buf_.size() > kBufferBytes) drain();
  return *this;
}

AtomicFile& AtomicFile::operator<<(char c) {
  buf_.push_back(c);
  if (buf_.size() > kBufferBytes) drain();
  return *this;
}

AtomicFile& AtomicFile::operator<<(real v) {
  char tmp[32];
  const auto res = std::to_chars(tmp, tmp + sizeof tmp, v);
  return *this << std::string_view(tmp, static_cast<size_t>(res.ptr - tmp));
}

AtomicFile& AtomicFile::operator<<(int64_t v) {
  char tmp[24];
  const auto res = std::to_chars(tmp, tmp + sizeof tmp, v);
  return *this << std::string_view(tmp, static_cast<size_t>(res.ptr - tmp));
}

void AtomicFile::write_bytes(const void* data, size_t bytes) {
  drain();
  if (bytes > 0 && std::fwrite(data, 1, bytes, fp_) != bytes) failed(errno);
}

void AtomicFile::flush() {
  drain();
  if (std::fflush(fp_) != 0) failed(errno);
}

std::string AtomicFile::contents() {
  flush();
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> in(std::fopen(tmp_.c_str(), "rb"), &std::fclose);
  if (!in) io_fail("cannot reopen temporary file", path_, errno);
  std::string bytes;
  char chunk[1 << 16];
  size_t got = 0;
  while ((got = std::fread(chunk, 1, sizeof chunk, in.get())) > 0) bytes.append(chunk, got);
  if (std::ferror(in.get())) io_fail("cannot read temporary file", path_, errno);
  return bytes;
}

void AtomicFile::publish() {
  const std::string bytes = contents();
  const std::string copy = tmp_ + ".pub";
  std::FILE* out = std::fopen(copy.c_str(), "wb");
  if (!out) io_fail("cannot create", path_, errno);
  const bool written = std::fwrite(bytes.data(), 1, bytes.size(), out) == bytes.size();
  int err = errno;
  const bool closed = std::fclose(out) == 0;
  if (written && !closed) err = errno;
  if (!written || !closed) {
    std::remove(copy.c_str());
    io_fail("write failed", path_, err);
  }
  if (std::rename(copy.c_str(), path_.c_str()) != 0) {
    err = errno;
    std::remove(copy.c_str());
    io_fail("cannot rename to final name", path_, err);
  }
}

void AtomicFile::commit() {
  flush();
  const int rc = std::fclose(fp_);
  fp_ = nullptr;
  if (rc != 0) io_fail("write failed", path_, errno);
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) io_fail("cannot rename to final name", path_, errno);
  committed_ = true;
}

std::string format_real(real v) {
  char tmp[32];
  const auto res = std::to_chars(tmp, tmp + sizeof tmp, v);
  return std::string(tmp, static_cast<size_t>(res.ptr - tmp));
}

}  // namespace culsm
