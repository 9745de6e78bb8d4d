#include "support.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "io/atomic_file.hpp"
#include "scenes.hpp"

namespace culsm::test {
namespace fs = std::filesystem;

std::string scratch_dir(const std::string& name) {
  static const fs::path root = [] {
    const fs::path r = fs::temp_directory_path() / ("culsm-tests-" + std::to_string(::getpid()));
    fs::create_directories(r);
    std::atexit([] { std::error_code ec; fs::remove_all(fs::temp_directory_path() / ("culsm-tests-" + std::to_string(::getpid())), ec); });
    return r;
  }();
  const fs::path d = root / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

void write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Session run_script(const std::string& text, BackendChoice backend, int threads, StepChoice step,
                   Precision precision, int lanes) {
  Session s;
  s.options.step = step;
  s.options.lanes = lanes;
  s.options.precision = precision;
  s.options.quiet = true;
  s.options.backend = backend;
  s.options.threads = threads;
  std::vector<std::string> lines;
  std::stringstream ss(text);
  std::string line;
  while (std::getline(ss, line)) lines.push_back(line);
  execute_script(s, lines, "test.in");
  return s;
}

std::map<std::string, std::vector<double>> read_thermo(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::string> cols;
  std::map<std::string, std::vector<double>> out;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string cell;
    if (cols.empty()) {
      while (std::getline(ss, cell, ',')) cols.push_back(cell);
      continue;
    }
    for (size_t c = 0; std::getline(ss, cell, ','); ++c) out[cols.at(c)].push_back(std::stod(cell));
  }
  return out;
}

Lattice triangular_lattice(int nx, int ny, double a, int clamp) {
  Lattice lat;
  const double h = a * std::sqrt(3.0) / 2;
  auto index = [&](int i, int j) { return j * nx + i; };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      lat.x.push_back(i * a + (j % 2) * a / 2);
      lat.y.push_back(j * h);
      lat.type.push_back(i < clamp ? 2 : (i >= nx - clamp ? 3 : 1));
    }
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      if (i + 1 < nx) lat.springs.emplace_back(index(i, j), index(i + 1, j));
      if (j + 1 < ny) {
        // Even rows reach up-left and up; odd rows (shifted right) reach up and up-right.
        const int left = (j % 2 == 0) ? i - 1 : i, right = left + 1;
        if (left >= 0) lat.springs.emplace_back(index(i, j), index(left, j + 1));
        if (right < nx) lat.springs.emplace_back(index(i, j), index(right, j + 1));
      }
    }
  return lat;
}

void write_lattice(const Lattice& lat, const std::string& path, int ntypes, int nspring_types) {
  AtomicFile f(path);
  double xmax = 0, ymax = 0;
  for (size_t k = 0; k < lat.x.size(); ++k) {
    xmax = std::max(xmax, lat.x[k]);
    ymax = std::max(ymax, lat.y[k]);
  }
  f << "triangular lattice\n\n" << static_cast<int64_t>(lat.x.size()) << " atoms\n"
    << static_cast<int64_t>(lat.springs.size()) << " bonds\n" << ntypes << " atom types\n" << nspring_types
    << " bond types\n\n-1 " << xmax + 1 << " xlo xhi\n-1 " << ymax + 1 << " ylo yhi\n-0.5 0.5 zlo zhi\n\nMasses\n\n";
  for (int t = 1; t <= ntypes; ++t) f << t << " 1\n";
  f << "\nAtoms # bond\n\n";
  for (size_t k = 0; k < lat.x.size(); ++k)
    f << static_cast<int64_t>(k + 1) << " 1 " << lat.type[k] << ' ' << lat.x[k] << ' ' << lat.y[k] << " 0\n";
  f << "\nBonds\n\n";
  for (size_t s = 0; s < lat.springs.size(); ++s)
    f << static_cast<int64_t>(s + 1) << " 1 " << lat.springs[s].first + 1 << ' ' << lat.springs[s].second + 1 << '\n';
  f.commit();
}

}  // namespace culsm::test

namespace culsm::test {

std::string pulled_lattice(const std::string& dir, const std::string& out, int nx, int ny, const std::string& spring,
                           double v) {
  write_lattice(triangular_lattice(nx, ny, 1, 2), dir + "/lat.data");
  std::ostringstream s;
  s.precision(17);
  s << "read_data " << dir << "/lat.data\nbond 1 " << spring << "\nfix 2 0 0 0\nfix 3 " << v << " 0 0\n"
    << "thermo 50 " << out << "/thermo.csv\ndump " << out << "/d.%d 250 id type x y vx vy sxx syy sxy\n";
  return s.str();
}

void write_cubic_block(const std::string& path, int nx, int ny, int nz, double jitter) {
  std::ostringstream data;
  data.precision(17);
  data << "cube\n\n" << nx * ny * nz << " atoms\n3 atom types\n\n-1 " << nx << " xlo xhi\n-1 " << ny
       << " ylo yhi\n-1 " << nz << " zlo zhi\n\nMasses\n\n1 1\n2 1\n3 1\n\nAtoms # atomic\n\n";
  int id = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        ++id;
        data << id << " " << (i == 0 ? 2 : i == nx - 1 ? 3 : 1) << " " << i + jitter * ((7 * id) % 5) << " " << j << " "
             << k << "\n";
      }
  write_file(path, data.str());
}

}  // namespace culsm::test
