#include "io/dump.hpp"

#include <algorithm>
#include <charconv>
#include <string_view>
#include <vector>

#include "io/atomic_file.hpp"

namespace culsm {
namespace {
constexpr const char* kNames[] = {"id", "type", "x", "y", "z", "vx", "vy", "vz",
                                  "sxx", "syy", "szz", "sxy", "sxz", "syz"};
}

bool DumpSpec::needs_stress() const {
  return std::any_of(columns.begin(), columns.end(), [](DumpColumn c) { return c >= DumpColumn::sxx; });
}

bool parse_dump_column(const std::string& name, DumpColumn& out) {
  for (int c = 0; c < static_cast<int>(std::size(kNames)); ++c) {
    if (name == kNames[c]) {
      out = static_cast<DumpColumn>(c);
      return true;
    }
  }
  return false;
}

std::string dump_path(const std::string& pattern, int64_t step) {
  std::string out = pattern;
  const auto pos = out.find("%d");
  if (pos != std::string::npos) out.replace(pos, 2, std::to_string(step));
  return out;
}

void format_dump(const DumpSpec& spec, const DumpFrame& frame, AtomicFile& os) {
  const System& sys = *frame.sys;
  const int64_t n = sys.n();
  os << "ITEM: TIMESTEP\n" << frame.step << "\nITEM: NUMBER OF ATOMS\n" << n << '\n';
  // In-plane: the data-file box grown to hold the current positions (LAMMPS boundary s, without
  // degenerate extents that readers reject); a 2D scene keeps its data-file z bounds.
  os << (sys.dim == 2 ? "ITEM: BOX BOUNDS ss ss pp\n" : "ITEM: BOX BOUNDS ss ss ss\n");
  for (int d = 0; d < 3; ++d) {
    real lo = sys.box.lo[d], hi = sys.box.hi[d];
    if (d < sys.dim) {
      const real* x = frame.x_of(d);
      for (int64_t i = 0; i < n; ++i) {
        lo = std::min(lo, x[i]);
        hi = std::max(hi, x[i]);
      }
    }
    os << lo << ' ' << hi << '\n';
  }
  os << "ITEM: ATOMS";
  for (const DumpColumn c : spec.columns) os << ' ' << kNames[static_cast<int>(c)];
  os << '\n';
  // Each column's array, resolved once; each line is formatted into a buffer with std::to_chars
  // and appended once (appending value by value, with the column dispatch, cost a fifth of a
  // dump's time: bench/bench_dump.py).
  struct Source {
    const int64_t* id = nullptr;
    const int32_t* type = nullptr;
    const real* value = nullptr;  // value[i * stride]: stride 0 for the 0 velocities of 2D's z
    int64_t stride = 1;
  };
  static constexpr real kZero = 0;
  std::vector<Source> sources;
  for (const DumpColumn c : spec.columns) {
    const int ci = static_cast<int>(c);
    Source src;
    if (c == DumpColumn::id) src.id = sys.id.data();
    else if (c == DumpColumn::type) src.type = sys.type.data();
    else if (c <= DumpColumn::z) src.value = frame.x_of(ci - 2);
    else if (c <= DumpColumn::vz) {
      src.value = frame.v_of(ci - 5);
      if (!src.value) src = Source{nullptr, nullptr, &kZero, 0};
    } else src.value = (*frame.stress)[ci - 8].data();
    sources.push_back(src);
  }
  // At most 24 characters a double ("-1.2345678901234567e-308"), 20 an integer, and a separator.
  std::vector<char> line(25 * sources.size() + 1);
  char* const end = line.data() + line.size();
  for (int64_t i = 0; i < n; ++i) {
    char* at = line.data();
    for (const Source& src : sources) {
      if (at != line.data()) *at++ = ' ';
      if (src.id) at = std::to_chars(at, end, src.id[i]).ptr;
      else if (src.type) at = std::to_chars(at, end, src.type[i]).ptr;
      else at = std::to_chars(at, end, src.value[i * src.stride]).ptr;
    }
    *at++ = '\n';
    os << std::string_view(line.data(), static_cast<size_t>(at - line.data()));
  }
}

}  // namespace culsm
