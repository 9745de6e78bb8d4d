// Thermo output: a table on stdout and, optionally, a CSV file. The CSV grows under a temporary
// name; it takes its final name at every checkpoint (which also carries it, restart.hpp) and when
// the script ends, so a killed run leaves the rows up to its last checkpoint and never a partial
// row. A run resumed from a checkpoint continues the CSV the checkpoint carries.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "backend/backend.hpp"
#include "io/atomic_file.hpp"
#include "model/system.hpp"

namespace culsm {

// The thermo CSV a checkpoint carried, for the resumed run to continue.
struct CarriedThermo {
  std::string csv;     // provenance line, header and rows as at the checkpoint; empty: none was written
  std::string source;  // the checkpoint file, for messages
  int64_t step = 0;    // its step: the resumed run writes the rows from this step on again
};

class ThermoWriter {
 public:
  ThermoWriter(int64_t every, std::string csv_path, bool quiet);
  // Not finished (an error ends the script): the rows written so far are published, best effort,
  // so a failed run keeps them as a killed one keeps those up to its last checkpoint.
  ~ThermoWriter();
  ThermoWriter(const ThermoWriter&) = delete;
  ThermoWriter& operator=(const ThermoWriter&) = delete;
  int64_t every() const { return every_; }
  // The CSV begins with the carried provenance line, header and rows of steps before
  // carried.step instead of a fresh header (see start_csv).
  void continue_from(CarriedThermo carried);
  // One row for the current step; columns are fixed by the first row, which is preceded by the
  // provenance line in the CSV.
  // A quasistatic run's rows (quasistatic set) add System::qs_tally: iterations, breaks, fmax and
  // converged; one CSV holds rows of one kind (a mix is an input error).
  void write(const System& sys, const Observation& obs, const std::string& provenance, bool quasistatic = false);
  // At a checkpoint: publishes the CSV under its final name and returns it for the checkpoint
  // to carry ("" without a CSV).
  std::string checkpoint();
  void finish();  // commits the CSV

 private:
  std::vector<std::string> header(const System& sys);
  void start_csv(const std::vector<std::string>& columns, const std::string& provenance);
  int64_t every_;
  std::string csv_path_;
  bool quiet_;
  bool continuing_ = false;
  CarriedThermo carried_;
  std::unique_ptr<AtomicFile> csv_;
  std::vector<int> fixed_types_;
  std::vector<std::array<bool, 3>> fixed_components_;
  bool started_ = false;
  bool quasistatic_ = false;  // the rows' kind, fixed by the first
};

}  // namespace culsm
