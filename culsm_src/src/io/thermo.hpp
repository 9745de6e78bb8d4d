// Thermo output: a table on stdout and, optionally, a CSV file that grows during the run under a
// temporary name and takes its final name when the script ends successfully.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "backend/backend.hpp"
#include "io/atomic_file.hpp"
#include "model/system.hpp"

namespace culsm {

class ThermoWriter {
 public:
  ThermoWriter(int64_t every, std::string csv_path, bool quiet);
  int64_t every() const { return every_; }
  // One row for the current step; columns are fixed by the first row, which is preceded by the
  // provenance line in the CSV.
  void write(const System& sys, const Observation& obs, const std::string& provenance);
  void finish();  // commits the CSV

 private:
  std::vector<std::string> header(const System& sys);
  int64_t every_;
  std::string csv_path_;
  bool quiet_;
  std::unique_ptr<AtomicFile> csv_;
  std::vector<int> fixed_types_;
  std::vector<std::array<bool, 3>> fixed_components_;
  bool started_ = false;
};

}  // namespace culsm
