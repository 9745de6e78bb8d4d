// libFuzzer target: the LAMMPS data-file reader. Any input must either load or fail with an
// InputError; a crash, a sanitizer report, another exception type or a hang is a bug.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

#include "io/data_file.hpp"
#include "io/errors.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = "/tmp/culsm-fuzz-data-" + std::to_string(::getpid());
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  try {
    (void)culsm::read_data_file(path);
  } catch (const culsm::InputError&) {
  }
  return 0;
}
