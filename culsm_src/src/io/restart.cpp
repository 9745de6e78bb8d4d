#include "io/restart.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <type_traits>

#include "io/atomic_file.hpp"
#include "io/errors.hpp"
#include "model/host_memory.hpp"

namespace culsm {
namespace {

constexpr char kMagic[8] = {'C', 'U', 'L', 'S', 'M', 'R', 'S', 'T'};
// 1: the state; 2: and the thermo CSV; 3: and the quasi-static predictor's positions and tally.
// All are read.
constexpr uint32_t kVersion = 3;

// Every field after the magic and the version, in file order: the one list the writer, the
// scanner and the reader walk, so they cannot disagree on the format. S is System or const
// System, T std::string or const std::string.
template <typename Archive, typename S, typename T>
void fields(Archive& ar, S& sys, T& thermo_csv, uint32_t version) {
  ar.pod(sys.dim);
  ar.pod(sys.box);
  ar.vec(sys.id);
  ar.vec(sys.type);
  for (int c = 0; c < 3; ++c) {
    ar.vec(sys.x[c]);
    ar.vec(sys.v[c]);
    ar.vec(sys.f[c]);
  }
  ar.pod(sys.forces_valid);
  ar.vec(sys.si);
  ar.vec(sys.sj);
  ar.vec(sys.stype);
  ar.vec(sys.k);
  ar.vec(sys.r0);
  ar.vec(sys.cutoff_code);
  ar.vec(sys.ptypes);
  ar.vec(sys.stypes);
  ar.pod(sys.step);
  ar.pod(sys.step_origin);
  ar.pod(sys.time_origin);
  ar.pod(sys.dt);
  ar.pod(sys.damping);
  ar.vec(sys.fix_anchor);
  ar.vec(sys.fix_origin);
  ar.pod(sys.halt_peak);
  if (version >= 2) ar.text(thermo_csv);
  if (version >= 3) {
    for (int c = 0; c < 3; ++c) ar.vec(sys.x_prev[c]);
    ar.pod(sys.qs_tally);
  }
}

class Out {
 public:
  explicit Out(AtomicFile& f) : f_(f) {}
  template <typename T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    f_.write_bytes(&v, sizeof v);
  }
  template <typename T>
  void vec(const std::vector<T>& v) {
    pod(static_cast<uint64_t>(v.size()));
    f_.write_bytes(v.data(), v.size() * sizeof(T));
  }
  void text(const std::string& s) {
    pod(static_cast<uint64_t>(s.size()));
    f_.write_bytes(s.data(), s.size());
  }

 private:
  AtomicFile& f_;
};

class In {
 public:
  In(std::FILE* fp, std::string path) : fp_(fp), path_(std::move(path)) {}
  template <typename T>
  void pod(T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (std::fread(&v, sizeof v, 1, fp_) != 1) truncated();
  }
  template <typename T>
  void vec(std::vector<T>& v) {
    uint64_t n = 0;
    pod(n);
    v.resize(n);
    if (n > 0 && std::fread(v.data(), sizeof(T), n, fp_) != n) truncated();
  }
  void text(std::string& s) {
    uint64_t n = 0;
    pod(n);
    s.resize(n);
    if (n > 0 && std::fread(s.data(), 1, n, fp_) != n) truncated();
  }
  [[noreturn]] void truncated() { throw InputError(path_ + ": truncated checkpoint"); }

 protected:
  std::FILE* fp_;
  std::string path_;
};

// Walks the file without allocating its arrays: every length must fit in the bytes that follow,
// so a corrupt length is reported as such rather than allocated, and the lengths give the
// scene's size for the memory check before anything is read.
class Scan : public In {
 public:
  Scan(std::FILE* fp, std::string path, uint64_t file_bytes) : In(fp, std::move(path)), size_(file_bytes) {}
  template <typename T>
  void vec(std::vector<T>& v) {
    length_[&v] = skip(sizeof(T));
  }
  void text(std::string& s) { length_[&s] = skip(1); }
  uint64_t length(const void* array) const { return length_.at(array); }
  // Reads a length and seeks past that many elements of `size` bytes.
  uint64_t skip(size_t size) {
    uint64_t n = 0;
    pod(n);
    const uint64_t left = size_ - static_cast<uint64_t>(std::ftell(fp_));
    if (n > left / size)
      throw InputError(path_ + ": corrupt checkpoint (an array of " + std::to_string(n) + " elements, " +
                       std::to_string(left) + " bytes left in the file)");
    if (std::fseek(fp_, static_cast<long>(n * size), SEEK_CUR) != 0) truncated();
    return n;
  }
  uint64_t trailing() const { return size_ - static_cast<uint64_t>(std::ftell(fp_)); }

 private:
  uint64_t size_;
  std::map<const void*, uint64_t> length_;
};

}  // namespace

void write_restart(const System& sys, const std::string& thermo_csv, const std::string& path) {
  AtomicFile file(path);
  Out o(file);
  file.write_bytes(kMagic, sizeof kMagic);
  o.pod(kVersion);
  fields(o, sys, thermo_csv, kVersion);
  file.commit();
}

Checkpoint read_restart(const std::string& path) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> fp(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!fp) throw InputError(path + ": cannot open checkpoint: " + std::strerror(errno));
  char magic[8];
  if (std::fread(magic, 1, sizeof magic, fp.get()) != sizeof magic || std::memcmp(magic, kMagic, sizeof magic) != 0)
    throw InputError(path + ": not a culsm checkpoint");
  In in(fp.get(), path);
  uint32_t version = 0;
  in.pod(version);
  if (version < 1 || version > kVersion)
    throw InputError(path + ": checkpoint format " + std::to_string(version) + ", this culsm reads formats 1 to " +
                     std::to_string(kVersion));
  const long body = std::ftell(fp.get());
  if (std::fseek(fp.get(), 0, SEEK_END) != 0) throw IoError(path + ": cannot seek: " + std::strerror(errno));
  const uint64_t file_bytes = static_cast<uint64_t>(std::ftell(fp.get()));
  std::fseek(fp.get(), body, SEEK_SET);
  {
    System shape;  // receives the scalar fields only
    std::string no_text;
    Scan scan(fp.get(), path, file_bytes);
    fields(scan, shape, no_text, version);
    if (scan.trailing() != 0)
      throw InputError(path + ": corrupt checkpoint (" + std::to_string(scan.trailing()) +
                       " bytes after the last field)");
    const uint64_t n = scan.length(&shape.id), m = scan.length(&shape.si);
    require_host_memory(scene_host_bytes(static_cast<int64_t>(n), static_cast<int64_t>(m)),
                        path + ": a checkpoint of " + std::to_string(n) + " particles and " + std::to_string(m) +
                            " springs");
  }
  std::fseek(fp.get(), body, SEEK_SET);
  Checkpoint cp;
  System& sys = cp.sys;
  fields(in, sys, cp.thermo_csv, version);
  // Consistency: every array must agree with the particle and spring counts.
  const size_t n = sys.id.size(), m = sys.si.size(), nt = sys.ptypes.size();
  bool ok = sys.type.size() == n && sys.sj.size() == m && sys.stype.size() == m && sys.k.size() == m &&
            sys.r0.size() == m && sys.cutoff_code.size() == m && sys.fix_anchor.size() == nt &&
            sys.fix_origin.size() == nt && (sys.dim == 2 || sys.dim == 3) && nt >= 2;
  for (int c = 0; c < 3; ++c) ok = ok && sys.x[c].size() == n && sys.v[c].size() == n && sys.f[c].size() == n;
  for (int c = 0; c < 3; ++c)  // the predictor's positions: none, or the scene's components
    ok = ok && (sys.x_prev[c].empty() || (sys.x_prev[c].size() == n && c < sys.dim)) &&
         sys.x_prev[c].empty() == (sys.x_prev[0].empty() || c >= sys.dim);
  for (size_t i = 0; ok && i < n; ++i) ok = sys.type[i] >= 1 && static_cast<size_t>(sys.type[i]) < nt;
  for (size_t s = 0; ok && s < m; ++s)
    ok = sys.si[s] >= 0 && static_cast<size_t>(sys.si[s]) < n && sys.sj[s] >= 0 && static_cast<size_t>(sys.sj[s]) < n;
  if (!ok) throw InputError(path + ": corrupt checkpoint (inconsistent arrays)");
  return cp;
}

}  // namespace culsm
