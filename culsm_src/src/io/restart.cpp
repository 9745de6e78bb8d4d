#include "io/restart.hpp"

#include <cstdio>
#include <cstring>
#include <memory>
#include <type_traits>

#include "io/atomic_file.hpp"
#include "io/errors.hpp"

namespace culsm {
namespace {

constexpr char kMagic[8] = {'C', 'U', 'L', 'S', 'M', 'R', 'S', 'T'};
constexpr uint32_t kVersion = 1;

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

 private:
  AtomicFile& f_;
};

class In {
 public:
  In(std::FILE* fp, std::string path) : fp_(fp), path_(std::move(path)) {}
  template <typename T>
  void pod(T& v) {
    if (std::fread(&v, sizeof v, 1, fp_) != 1) truncated();
  }
  template <typename T>
  void vec(std::vector<T>& v, uint64_t limit) {
    uint64_t n = 0;
    pod(n);
    if (n > limit) throw InputError(path_ + ": corrupt checkpoint (array length " + std::to_string(n) + ")");
    v.resize(n);
    if (n > 0 && std::fread(v.data(), sizeof(T), n, fp_) != n) truncated();
  }
  [[noreturn]] void truncated() { throw InputError(path_ + ": truncated checkpoint"); }

 private:
  std::FILE* fp_;
  std::string path_;
};

}  // namespace

void write_restart(const System& sys, const std::string& path) {
  AtomicFile file(path);
  Out o(file);
  file.write_bytes(kMagic, sizeof kMagic);
  o.pod(kVersion);
  o.pod(sys.dim);
  o.pod(sys.box);
  o.vec(sys.id);
  o.vec(sys.type);
  for (int c = 0; c < 3; ++c) {
    o.vec(sys.x[c]);
    o.vec(sys.v[c]);
    o.vec(sys.f[c]);
  }
  o.pod(sys.forces_valid);
  o.vec(sys.si);
  o.vec(sys.sj);
  o.vec(sys.stype);
  o.vec(sys.k);
  o.vec(sys.r0);
  o.vec(sys.cutoff_code);
  o.vec(sys.ptypes);
  o.vec(sys.stypes);
  o.pod(sys.step);
  o.pod(sys.step_origin);
  o.pod(sys.time_origin);
  o.pod(sys.dt);
  o.pod(sys.damping);
  o.vec(sys.fix_anchor);
  o.vec(sys.fix_origin);
  o.pod(sys.halt_peak);
  file.commit();
}

System read_restart(const std::string& path) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> fp(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!fp) throw InputError(path + ": cannot open checkpoint: " + std::strerror(errno));
  In in(fp.get(), path);
  char magic[8];
  if (std::fread(magic, 1, sizeof magic, fp.get()) != sizeof magic || std::memcmp(magic, kMagic, sizeof magic) != 0)
    throw InputError(path + ": not a culsm checkpoint");
  uint32_t version = 0;
  in.pod(version);
  if (version != kVersion)
    throw InputError(path + ": checkpoint format " + std::to_string(version) + ", this culsm reads " + std::to_string(kVersion));
  constexpr uint64_t kMax = uint64_t{1} << 34;
  System sys;
  in.pod(sys.dim);
  in.pod(sys.box);
  in.vec(sys.id, kMax);
  in.vec(sys.type, kMax);
  for (int c = 0; c < 3; ++c) {
    in.vec(sys.x[c], kMax);
    in.vec(sys.v[c], kMax);
    in.vec(sys.f[c], kMax);
  }
  in.pod(sys.forces_valid);
  in.vec(sys.si, kMax);
  in.vec(sys.sj, kMax);
  in.vec(sys.stype, kMax);
  in.vec(sys.k, kMax);
  in.vec(sys.r0, kMax);
  in.vec(sys.cutoff_code, kMax);
  in.vec(sys.ptypes, kMax);
  in.vec(sys.stypes, kMax);
  in.pod(sys.step);
  in.pod(sys.step_origin);
  in.pod(sys.time_origin);
  in.pod(sys.dt);
  in.pod(sys.damping);
  in.vec(sys.fix_anchor, kMax);
  in.vec(sys.fix_origin, kMax);
  in.pod(sys.halt_peak);
  // Consistency: every array must agree with the particle and spring counts.
  const size_t n = sys.id.size(), m = sys.si.size(), nt = sys.ptypes.size();
  bool ok = sys.type.size() == n && sys.sj.size() == m && sys.stype.size() == m && sys.k.size() == m &&
            sys.r0.size() == m && sys.cutoff_code.size() == m && sys.fix_anchor.size() == nt &&
            sys.fix_origin.size() == nt && (sys.dim == 2 || sys.dim == 3) && nt >= 2;
  for (int c = 0; c < 3; ++c) ok = ok && sys.x[c].size() == n && sys.v[c].size() == n && sys.f[c].size() == n;
  for (size_t i = 0; ok && i < n; ++i) ok = sys.type[i] >= 1 && static_cast<size_t>(sys.type[i]) < nt;
  for (size_t s = 0; ok && s < m; ++s)
    ok = sys.si[s] >= 0 && static_cast<size_t>(sys.si[s]) < n && sys.sj[s] >= 0 && static_cast<size_t>(sys.sj[s]) < n;
  if (!ok) throw InputError(path + ": corrupt checkpoint (inconsistent arrays)");
  return sys;
}

}  // namespace culsm
