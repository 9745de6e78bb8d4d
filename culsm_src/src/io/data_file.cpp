#include "io/data_file.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <optional>
#include <unordered_map>

#include "io/atomic_file.hpp"
#include "io/errors.hpp"
#include "io/tokens.hpp"
#include "model/host_memory.hpp"

namespace culsm {
namespace {

struct Line {
  long number = 0;
  std::string text;
};

// The file one line at a time, so that the header is parsed and the scene's memory checked before
// the bulk of the file is read (a file that declares 1e9 atoms is refused at its header, without
// first reading gigabytes of text into memory).
class LineReader {
 public:
  explicit LineReader(std::istream& in) : in_(in) {}
  // The next line; false at the end of the file.
  bool next(Line& out) {
    if (held_) {
      out = std::move(*held_);
      held_.reset();
      return true;
    }
    if (!std::getline(in_, out.text)) return false;
    out.number = ++count_;
    return true;
  }
  void put_back(Line line) { held_ = std::move(line); }
  long count() const { return count_; }  // lines read so far

 private:
  std::istream& in_;
  long count_ = 0;
  std::optional<Line> held_;
};

struct Header {
  int64_t natoms = -1, nbonds = 0;
  int64_t ntypes = -1, nbond_types = 0;
  Box box;
  bool has_box[3] = {false, false, false};
};

// Sections this reader understands; coefficient sections are skipped (the script sets them).
enum class Section { masses, atoms, velocities, bonds, skipped_coeffs, unknown };

Section section_of(const std::vector<std::string>& tok) {
  if (tok.size() == 1 && tok[0] == "Masses") return Section::masses;
  if (tok.size() == 1 && tok[0] == "Atoms") return Section::atoms;
  if (tok.size() == 1 && tok[0] == "Velocities") return Section::velocities;
  if (tok.size() == 1 && tok[0] == "Bonds") return Section::bonds;
  if (tok.size() == 2 && tok[1] == "Coeffs" && (tok[0] == "Pair" || tok[0] == "Bond")) return Section::skipped_coeffs;
  return Section::unknown;
}

template <class Token>
bool is_section_keyword(const std::vector<Token>& tok) {
  if (tok.empty()) return false;
  const char c = tok[0][0];
  return (c >= 'A' && c <= 'Z');
}

void parse_header_line(const std::vector<std::string>& tok, const Where& at, Header& h) {
  const auto n = tok.size();
  auto key = [&](size_t from) {
    std::string k;
    for (size_t i = from; i < n; ++i) k += (i > from ? " " : "") + tok[i];
    return k;
  };
  if (n >= 2) {
    const std::string k = key(1);
    if (k == "atoms") { h.natoms = parse_int(tok[0], at, "atom count"); return; }
    if (k == "bonds") { h.nbonds = parse_int(tok[0], at, "bond count"); return; }
    if (k == "atom types") { h.ntypes = parse_int(tok[0], at, "atom type count"); return; }
    if (k == "bond types") { h.nbond_types = parse_int(tok[0], at, "bond type count"); return; }
    if (k == "angles" || k == "dihedrals" || k == "impropers" || k == "angle types" ||
        k == "dihedral types" || k == "improper types") {
      if (parse_int(tok[0], at, "count") != 0) fail(at, "angles, dihedrals and impropers are not supported");
      return;
    }
    if (k == "extra bond per atom" || k == "extra special per atom") return;
  }
  if (n == 4) {
    static const char* lo[3] = {"xlo", "ylo", "zlo"};
    static const char* hi[3] = {"xhi", "yhi", "zhi"};
    for (int d = 0; d < 3; ++d) {
      if (tok[2] == lo[d] && tok[3] == hi[d]) {
        h.box.lo[d] = parse_real(tok[0], at, "box bound");
        h.box.hi[d] = parse_real(tok[1], at, "box bound");
        if (h.box.hi[d] < h.box.lo[d]) fail(at, std::string(lo[d]) + " is larger than " + hi[d]);
        h.has_box[d] = true;
        return;
      }
    }
  }
  if (n == 6 && tok[3] == "xy") fail(at, "triclinic boxes are not supported");
  fail(at, "unrecognised header line");
}

}  // namespace

System read_data_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open data file");
  LineReader reader(in);
  Line line;
  if (!reader.next(line)) throw InputError(path + ":1: empty data file");  // line 1 is the title

  Header h;
  long header_end_line = 0;
  while (reader.next(line)) {
    const auto tok = tokenize(line.text);
    if (tok.empty()) continue;
    if (is_section_keyword(tok)) {
      header_end_line = line.number;
      reader.put_back(std::move(line));
      break;
    }
    parse_header_line(tok, {path, line.number}, h);
  }
  const Where header_end{path, header_end_line > 0 ? header_end_line : reader.count()};
  if (h.natoms < 0) fail(header_end, "header has no 'atoms' count");
  if (h.natoms == 0) fail(header_end, "data file has no atoms");
  if (h.ntypes <= 0) fail(header_end, "header has no positive 'atom types' count");
  if (h.nbonds < 0 || h.nbond_types < 0) fail(header_end, "negative bond counts");
  if (h.nbonds > 0 && h.nbond_types <= 0) fail(header_end, "bonds given but 'bond types' is missing");
  if (h.natoms > INT32_MAX || h.nbonds > INT32_MAX) fail(header_end, "more than 2^31 atoms or bonds");
  // Every type has a table entry from the start (a later `mass T` or `bond T` may name any), so
  // a type count is capped, not only checked against memory: the fuzzer found a header of 6.7e18
  // bond types. 2^20 is thousands of times what a lattice model uses (phases x shells).
  constexpr int64_t kMaxTypes = int64_t{1} << 20;
  if (h.ntypes > kMaxTypes || h.nbond_types > kMaxTypes)
    fail(header_end, "more than " + std::to_string(kMaxTypes) + " atom types or bond types (header: " +
                         std::to_string(h.ntypes) + " and " + std::to_string(h.nbond_types) + ")");
  // Refused here, before any per-atom array exists, rather than in a bad_alloc halfway through.
  const uint64_t type_tables = static_cast<uint64_t>(h.ntypes + 1) * sizeof(ParticleType) +
                               static_cast<uint64_t>(h.nbond_types + 1) * sizeof(SpringType);
  require_host_memory(scene_host_bytes(h.natoms, h.nbonds) + type_tables,
                      path + ": a scene of " + std::to_string(h.natoms) + " atoms and " + std::to_string(h.nbonds) +
                          " bonds");

  System sys;
  sys.box = h.box;
  sys.ptypes.assign(static_cast<size_t>(h.ntypes) + 1, ParticleType{});
  sys.stypes.assign(static_cast<size_t>(h.nbond_types) + 1, SpringType{});

  // Raw per-atom rows keyed by id, sorted afterwards.
  std::vector<int64_t> ids;
  std::vector<int32_t> types;
  std::array<std::vector<real>, 3> pos, vel;
  std::vector<int64_t> vel_ids;
  std::vector<std::array<int64_t, 3>> bonds;  // type, id_i, id_j
  std::vector<long> bond_lines, atom_lines, vel_lines;
  bool seen[4] = {false, false, false, false};

  while (reader.next(line)) {
    const auto tok = tokenize(line.text);
    const Where at{path, line.number};
    if (tok.empty()) continue;
    const Section sec = section_of(tok);
    if (sec == Section::unknown) fail(at, "unknown or unsupported section '" + tok[0] + "'");
    const std::string style = comment_of(line.text);
    int64_t count = 0;
    switch (sec) {
      case Section::masses: count = h.ntypes; break;
      case Section::atoms: count = h.natoms; break;
      case Section::velocities: count = h.natoms; break;
      case Section::bonds: count = h.nbonds; break;
      case Section::skipped_coeffs: count = tok[0] == "Pair" ? h.ntypes : h.nbond_types; break;
      case Section::unknown: break;
    }
    if (sec != Section::skipped_coeffs) {
      const int idx = static_cast<int>(sec);
      if (seen[idx]) fail(at, "section '" + tok[0] + "' appears twice");
      seen[idx] = true;
    }
    int64_t got = 0;
    int atom_cols = 0;  // 5 = atomic, 6 = bond (without image flags)
    if (sec == Section::atoms) {
      if (style == "bond") atom_cols = 6;
      else if (style == "atomic") atom_cols = 5;
      else if (!style.empty()) fail(at, "atom style '" + style + "' is not supported (bond or atomic)");
    }
    std::vector<std::string_view> row;  // views into line.text, reused for every row
    while (got < count) {
      if (!reader.next(line))
        fail({path, reader.count()}, "section '" + tok[0] + "' ends after " + std::to_string(got) + " of " +
                                         std::to_string(count) + " lines");
      tokenize(line.text, row);
      const Where rw{path, line.number};
      if (row.empty()) continue;
      if (is_section_keyword(row))
        fail(rw, "section '" + tok[0] + "' has " + std::to_string(got) + " lines, header says " + std::to_string(count));
      ++got;
      switch (sec) {
        case Section::masses: {
          if (row.size() != 2) fail(rw, "Masses line needs 'type mass'");
          const int64_t t = parse_int(row[0], rw, "atom type");
          if (t < 1 || t > h.ntypes) fail(rw, "atom type " + std::string(row[0]) + " is out of range 1.." + std::to_string(h.ntypes));
          const real m = parse_real(row[1], rw, "mass");
          if (m <= 0) fail(rw, "mass must be positive, got " + std::string(row[1]));
          sys.ptypes[t].mass = m;
          sys.ptypes[t].mass_set = true;
          break;
        }
        case Section::atoms: {
          int cols = atom_cols;
          if (cols == 0) {
            if (row.size() == 6 || row.size() == 9) cols = 6;
            else if (row.size() == 5 || row.size() == 8) cols = 5;
            else fail(rw, "Atoms line has " + std::to_string(row.size()) + " columns; expected bond (id mol type x y z) or atomic (id type x y z)");
          }
          if (row.size() != static_cast<size_t>(cols) && row.size() != static_cast<size_t>(cols + 3))
            fail(rw, "Atoms line has " + std::to_string(row.size()) + " columns, style needs " + std::to_string(cols));
          const int64_t id = parse_int(row[0], rw, "atom id");
          if (id < 1) fail(rw, "atom id must be positive, got " + std::string(row[0]));
          if (cols == 6) parse_int(row[1], rw, "molecule id");
          const int64_t t = parse_int(row[cols - 4], rw, "atom type");
          if (t < 1 || t > h.ntypes) fail(rw, "atom type " + std::string(row[cols - 4]) + " is out of range 1.." + std::to_string(h.ntypes));
          ids.push_back(id);
          atom_lines.push_back(rw.line);
          types.push_back(static_cast<int32_t>(t));
          for (int d = 0; d < 3; ++d) pos[d].push_back(parse_real(row[cols - 3 + d], rw, "coordinate"));
          break;
        }
        case Section::velocities: {
          if (row.size() != 4) fail(rw, "Velocities line needs 'id vx vy vz'");
          vel_ids.push_back(parse_int(row[0], rw, "atom id"));
          vel_lines.push_back(rw.line);
          for (int d = 0; d < 3; ++d) vel[d].push_back(parse_real(row[1 + d], rw, "velocity"));
          break;
        }
        case Section::bonds: {
          if (row.size() != 4) fail(rw, "Bonds line needs 'id type atom1 atom2'");
          parse_int(row[0], rw, "bond id");
          const int64_t t = parse_int(row[1], rw, "bond type");
          if (t < 1 || t > h.nbond_types)
            fail(rw, "bond type " + std::string(row[1]) + " is out of range 1.." + std::to_string(h.nbond_types));
          bonds.push_back({t, parse_int(row[2], rw, "atom id"), parse_int(row[3], rw, "atom id")});
          bond_lines.push_back(rw.line);
          break;
        }
        case Section::skipped_coeffs:
        case Section::unknown: break;
      }
    }
  }
  if (!seen[static_cast<int>(Section::atoms)]) fail({path, reader.count()}, "no 'Atoms' section");
  if (h.nbonds > 0 && !seen[static_cast<int>(Section::bonds)])
    fail({path, reader.count()}, "header declares bonds but there is no 'Bonds' section");

  // Sort particles by id; ids need not be contiguous but must be unique.
  const size_t n = ids.size();
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t{0});
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return ids[a] < ids[b]; });
  sys.id.resize(n);
  sys.type.resize(n);
  for (int d = 0; d < 3; ++d) {
    sys.x[d].resize(n);
    sys.v[d].assign(n, 0);
    sys.f[d].assign(n, 0);
  }
  for (size_t k = 0; k < n; ++k) {
    const size_t o = order[k];
    sys.id[k] = ids[o];
    sys.type[k] = types[o];
    for (int d = 0; d < 3; ++d) sys.x[d][k] = pos[d][o];
    if (k > 0 && sys.id[k] == sys.id[k - 1])
      fail({path, std::max(atom_lines[o], atom_lines[order[k - 1]])},
           "atom id " + std::to_string(sys.id[k]) + " appears twice in 'Atoms'");
  }
  std::unordered_map<int64_t, int32_t> index_of;
  index_of.reserve(n * 2);
  for (size_t k = 0; k < n; ++k) index_of.emplace(sys.id[k], static_cast<int32_t>(k));
  for (size_t r = 0; r < vel_ids.size(); ++r) {
    const auto it = index_of.find(vel_ids[r]);
    if (it == index_of.end())
      fail({path, vel_lines[r]}, "'Velocities' names atom id " + std::to_string(vel_ids[r]) + ", which is not in 'Atoms'");
    for (int d = 0; d < 3; ++d) sys.v[d][it->second] = vel[d][r];
  }
  sys.si.reserve(bonds.size());
  sys.sj.reserve(bonds.size());
  sys.stype.reserve(bonds.size());
  for (size_t b = 0; b < bonds.size(); ++b) {
    const Where rw{path, bond_lines[b]};
    const auto a = index_of.find(bonds[b][1]);
    const auto c = index_of.find(bonds[b][2]);
    if (a == index_of.end()) fail(rw, "bond to missing atom id " + std::to_string(bonds[b][1]));
    if (c == index_of.end()) fail(rw, "bond to missing atom id " + std::to_string(bonds[b][2]));
    if (a->second == c->second) fail(rw, "bond joins atom " + std::to_string(bonds[b][1]) + " to itself");
    sys.si.push_back(a->second);
    sys.sj.push_back(c->second);
    sys.stype.push_back(static_cast<int32_t>(bonds[b][0]));
  }
  const size_t m = sys.si.size();
  sys.k.assign(m, 0);
  sys.r0.assign(m, 0);
  sys.cutoff_code.assign(m, 0);

  // Dimension: 2 when every z is equal (the engine default); `dimension` may override.
  const auto [zmin, zmax] = std::minmax_element(sys.x[2].begin(), sys.x[2].end());
  sys.dim = (*zmin == *zmax) ? 2 : 3;
  sys.fix_anchor.assign(sys.ptypes.size(), -1);
  sys.fix_origin.assign(sys.ptypes.size(), {0, 0, 0});
  return sys;
}

namespace {

// Every spring but those broken for good. A spring of a type without a `bond` definition has no
// state yet (its cutoff code is still 0, which would read as broken) and is written.
bool written(const System& sys, int64_t s) {
  return !sys.stypes[sys.stype[s]].defined || !is_broken_for_good(sys.cutoff_code[s]);
}

}  // namespace

void write_data_file(const System& sys, const std::string& path, const std::string& title) {
  AtomicFile os(path);
  int64_t intact = 0;
  for (int64_t s = 0; s < sys.m(); ++s) intact += written(sys, s) ? 1 : 0;
  os << title << "\n\n"
     << sys.n() << " atoms\n"
     << intact << " bonds\n"
     << sys.ntypes() << " atom types\n"
     << std::max(1, sys.nspring_types()) << " bond types\n\n";
  static const char* ax[3] = {"x", "y", "z"};
  for (int d = 0; d < 3; ++d) os << sys.box.lo[d] << ' ' << sys.box.hi[d] << ' ' << ax[d] << "lo " << ax[d] << "hi\n";
  os << "\nMasses\n\n";
  for (int t = 1; t <= sys.ntypes(); ++t) os << t << ' ' << sys.ptypes[t].mass << '\n';
  os << "\nAtoms # bond\n\n";
  for (int64_t i = 0; i < sys.n(); ++i)
    os << sys.id[i] << " 1 " << sys.type[i] << ' ' << sys.x[0][i] << ' ' << sys.x[1][i] << ' '
       << sys.x[2][i] << '\n';
  os << "\nVelocities\n\n";
  for (int64_t i = 0; i < sys.n(); ++i)
    os << sys.id[i] << ' ' << sys.v[0][i] << ' ' << sys.v[1][i] << ' ' << sys.v[2][i] << '\n';
  if (intact > 0) {
    os << "\nBonds\n\n";
    int64_t b = 0;
    for (int64_t s = 0; s < sys.m(); ++s)
      if (written(sys, s))
        os << ++b << ' ' << sys.stype[s] << ' ' << sys.id[sys.si[s]] << ' ' << sys.id[sys.sj[s]] << '\n';
  }
  os.commit();
}

}  // namespace culsm
