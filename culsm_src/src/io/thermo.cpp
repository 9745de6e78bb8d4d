#include "io/thermo.hpp"

#include <cstdio>

namespace culsm {

ThermoWriter::ThermoWriter(int64_t every, std::string csv_path, bool quiet)
    : every_(every), csv_path_(std::move(csv_path)), quiet_(quiet) {
  if (!csv_path_.empty()) csv_ = std::make_unique<AtomicFile>(csv_path_);
}

std::vector<std::string> ThermoWriter::header(const System& sys) {
  std::vector<std::string> h = {"step", "time", "pe", "ke", "etotal", "intact", "broken"};
  static const char* ax[3] = {"x", "y", "z"};
  for (int t = 1; t <= sys.ntypes(); ++t) {
    const auto& pt = sys.ptypes[t];
    if (!pt.is_fixed()) continue;
    fixed_types_.push_back(t);
    fixed_components_.push_back(pt.fixed);
    for (int c = 0; c < sys.dim; ++c)
      if (pt.fixed[c]) h.push_back(std::string("d") + ax[c] + "_" + std::to_string(t));
    for (int c = 0; c < sys.dim; ++c) h.push_back(std::string("f") + ax[c] + "_" + std::to_string(t));
  }
  return h;
}

void ThermoWriter::write(const System& sys, const Observation& obs, const std::string& provenance) {
  if (!started_) {
    const auto h = header(sys);
    if (csv_) {
      *csv_ << "# " << provenance << '\n';
      for (size_t c = 0; c < h.size(); ++c) *csv_ << (c ? "," : "") << h[c];
      *csv_ << '\n';
    }
    if (!quiet_) {  // the table has the CSV's columns
      std::printf("%10s %14s %22s %22s %22s %10s %10s", "step", "time", "pe", "ke", "etotal", "intact", "broken");
      for (size_t c = 7; c < h.size(); ++c) std::printf(" %22s", h[c].c_str());
      std::printf("\n");
    }
    started_ = true;
  }
  std::vector<real> values = {obs.pe, obs.ke, obs.pe + obs.ke};
  for (size_t k = 0; k < fixed_types_.size(); ++k) {
    const int t = fixed_types_[k];
    const bool anchored = sys.fix_anchor[t] >= 0;
    for (int c = 0; c < sys.dim; ++c)
      if (fixed_components_[k][c]) values.push_back(anchored ? obs.anchor[t][c] - sys.fix_origin[t][c] : real(0));
    for (int c = 0; c < sys.dim; ++c) values.push_back(obs.reaction[t][c]);
  }
  if (csv_) {
    *csv_ << sys.step << ',' << sys.time() << ',' << values[0] << ',' << values[1] << ',' << values[2] << ','
          << obs.intact << ',' << obs.broken;
    for (size_t c = 3; c < values.size(); ++c) *csv_ << ',' << values[c];
    *csv_ << '\n';
    csv_->flush();
  }
  if (!quiet_) {
    std::printf("%10lld %14.6g %22.15g %22.15g %22.15g %10lld %10lld", static_cast<long long>(sys.step), sys.time(),
                obs.pe, obs.ke, obs.pe + obs.ke, static_cast<long long>(obs.intact), static_cast<long long>(obs.broken));
    for (size_t c = 3; c < values.size(); ++c) std::printf(" %22.15g", values[c]);
    std::printf("\n");
    std::fflush(stdout);
  }
}

void ThermoWriter::finish() {
  if (csv_) csv_->commit();
  csv_.reset();
}

}  // namespace culsm
