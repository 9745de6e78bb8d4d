#include "io/thermo.hpp"

#include <charconv>
#include <cstdio>

#include "io/errors.hpp"

namespace culsm {
namespace {

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// A carried CSV cut at its step: the provenance line, the header, and the rows of earlier steps.
struct Prefix {
  std::string provenance, header, rows;
};

Prefix cut(const CarriedThermo& c) {
  Prefix p;
  size_t at = 0;
  auto next_line = [&](std::string& line) {
    if (at >= c.csv.size()) return false;
    const size_t end = c.csv.find('\n', at);
    if (end == std::string::npos)
      throw InputError(c.source + ": corrupt checkpoint (thermo CSV without a final newline)");
    line.assign(c.csv, at, end - at);
    at = end + 1;
    return true;
  };
  if (!next_line(p.provenance) || p.provenance.rfind("# culsm ", 0) != 0 || !next_line(p.header))
    throw InputError(c.source + ": corrupt checkpoint (thermo CSV without its provenance line and header)");
  const size_t rows_begin = at;
  std::string line;
  for (size_t row_begin = at; next_line(line); row_begin = at) {
    int64_t step = 0;
    const auto res = std::from_chars(line.data(), line.data() + line.size(), step);
    if (res.ec != std::errc() || res.ptr == line.data() + line.size() || *res.ptr != ',')
      throw InputError(c.source + ": corrupt checkpoint (thermo row '" + line.substr(0, 40) + "')");
    if (step >= c.step) {
      at = row_begin;
      break;
    }
  }
  p.rows.assign(c.csv, rows_begin, at - rows_begin);
  return p;
}

}  // namespace

ThermoWriter::ThermoWriter(int64_t every, std::string csv_path, bool quiet)
    : every_(every), csv_path_(std::move(csv_path)), quiet_(quiet) {
  if (!csv_path_.empty()) csv_ = std::make_unique<AtomicFile>(csv_path_);
}

ThermoWriter::~ThermoWriter() {
  if (!csv_ || !started_) return;
  try {
    csv_->publish();
  } catch (const Error&) {  // the error that ended the script is the one to report
  }
}

void ThermoWriter::continue_from(CarriedThermo carried) {
  carried_ = std::move(carried);
  continuing_ = true;
}

void ThermoWriter::start_csv(const std::vector<std::string>& columns, const std::string& provenance) {
  std::string head;
  for (size_t c = 0; c < columns.size(); ++c) head += (c ? "," : "") + columns[c];
  const std::string own = "# " + provenance;
  if (continuing_ && carried_.csv.empty()) {
    std::fprintf(stderr, "culsm: warning: %s carries no thermo rows: %s starts at step %lld\n",
                 carried_.source.c_str(), csv_path_.c_str(), static_cast<long long>(carried_.step));
    continuing_ = false;
  }
  if (!continuing_) {
    *csv_ << own << '\n' << head << '\n';
    return;
  }
  Prefix p = cut(carried_);
  if (p.header != head)
    throw InputError(carried_.source + ": the checkpointed run's thermo columns '" + p.header +
                     "' differ from this run's '" + head + "' (a fix added or removed?)");
  // The provenance line stays the original run's; a run resumed by another build, backend or
  // thread count appends itself, so the file says what produced every row. An unchanged one adds
  // nothing: the resumed CSV is then byte for byte the uninterrupted run's.
  if (p.provenance != own && !ends_with(p.provenance, " by " + provenance))
    p.provenance += "; resumed at step " + std::to_string(carried_.step) + " by " + provenance;
  *csv_ << p.provenance << '\n' << head << '\n' << p.rows;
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

void ThermoWriter::write(const System& sys, const Observation& obs, const std::string& provenance,
                         bool quasistatic) {
  const QuasiStaticTally* qs = quasistatic ? &sys.qs_tally : nullptr;
  if (started_ && quasistatic_ != quasistatic)
    throw InputError((csv_path_.empty() ? std::string("thermo") : csv_path_) +
                     ": a thermo CSV holds rows of one kind; give `quasistatic` and `run` their own `thermo` command");
  if (!started_) {
    quasistatic_ = quasistatic;
    auto h = header(sys);
    if (qs) h.insert(h.end(), {"iterations", "breaks", "fmax", "converged"});
    if (csv_) start_csv(h, provenance);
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
    if (qs) *csv_ << ',' << qs->iterations << ',' << qs->breaks << ',' << qs->fmax << ',' << qs->converged;
    *csv_ << '\n';
    csv_->flush();
  }
  if (!quiet_) {
    std::printf("%10lld %14.6g %22.15g %22.15g %22.15g %10lld %10lld", static_cast<long long>(sys.step), sys.time(),
                obs.pe, obs.ke, obs.pe + obs.ke, static_cast<long long>(obs.intact), static_cast<long long>(obs.broken));
    for (size_t c = 3; c < values.size(); ++c) std::printf(" %22.15g", values[c]);
    if (qs)
      std::printf(" %22lld %22lld %22.15g %22d", static_cast<long long>(qs->iterations),
                  static_cast<long long>(qs->breaks), qs->fmax, qs->converged);
    std::printf("\n");
    std::fflush(stdout);
  }
}

std::string ThermoWriter::checkpoint() {
  if (!csv_) return "";
  if (started_) {
    csv_->publish();
    return csv_->contents();
  }
  // No row yet in this run (a resumed run's checkpoint at its first step, between thermo steps):
  // the next checkpoint still carries what this one was given.
  if (!continuing_ || carried_.csv.empty()) return "";
  const Prefix p = cut(carried_);
  return p.provenance + '\n' + p.header + '\n' + p.rows;
}

void ThermoWriter::finish() {
  if (csv_) csv_->commit();
  csv_.reset();
}

}  // namespace culsm
