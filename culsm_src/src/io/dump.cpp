#include "io/dump.hpp"

#include <algorithm>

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
    if (d < sys.dim)
      for (int64_t i = 0; i < n; ++i) {
        lo = std::min(lo, frame.x(d, i));
        hi = std::max(hi, frame.x(d, i));
      }
    os << lo << ' ' << hi << '\n';
  }
  os << "ITEM: ATOMS";
  for (const DumpColumn c : spec.columns) os << ' ' << kNames[static_cast<int>(c)];
  os << '\n';
  for (int64_t i = 0; i < n; ++i) {
    bool first = true;
    for (const DumpColumn c : spec.columns) {
      if (!first) os << ' ';
      first = false;
      const int ci = static_cast<int>(c);
      if (c == DumpColumn::id) os << sys.id[i];
      else if (c == DumpColumn::type) os << sys.type[i];
      else if (c <= DumpColumn::z) os << frame.x(ci - 2, i);
      else if (c <= DumpColumn::vz) os << frame.v(ci - 5, i);
      else os << (*frame.stress)[ci - 8][i];
    }
    os << '\n';
  }
}

}  // namespace culsm
