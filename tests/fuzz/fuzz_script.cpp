// libFuzzer target: the script interpreter, in a scratch folder with a small valid data file.
// Runs are capped at 200 steps, quasi-static loading at 20 increments and 1000 FIRE iterations per
// relaxation by the harness (a fuzzed `run 1 1e12` is valid input, not a bug);
// every other command runs as written. Engine errors are expected; anything else is a bug.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "app/session.hpp"
#include "io/errors.hpp"
#include "io/tokens.hpp"

namespace {

const char* kData =
    "fuzz\n\n4 atoms\n4 bonds\n2 atom types\n2 bond types\n\n-1 12 xlo xhi\n-1 12 ylo yhi\n-0.5 0.5 zlo zhi\n\n"
    "Masses\n\n1 1\n2 2\n\nAtoms # bond\n\n1 1 1 0 0 0\n2 1 1 10 0 0\n3 1 2 0 10 0\n4 1 2 10 10 0\n\n"
    "Bonds\n\n1 1 1 2\n2 1 3 4\n3 2 1 3\n4 2 2 4\n";

std::string scratch() {
  static const std::string dir = [] {
    const auto d = std::filesystem::temp_directory_path() / ("culsm-fuzz-script-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    std::FILE* f = std::fopen((d / "a.data").c_str(), "wb");
    std::fputs(kData, f);
    std::fclose(f);
    return d.string();
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // Relative output paths of the script land in the scratch folder; the fuzzer's own working
  // directory is restored afterwards (it reads its corpus by relative paths).
  const std::filesystem::path previous = std::filesystem::current_path();
  std::filesystem::current_path(scratch());
  struct Restore {
    std::filesystem::path dir;
    ~Restore() { std::filesystem::current_path(dir); }
  } restore{previous};
  std::vector<std::string> lines;
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  for (std::string line; std::getline(in, line);) {
    auto tok = culsm::tokenize(line);
    if (tok.size() >= 3 && tok[0] == "run") {
      char* end = nullptr;
      const long long n = std::strtoll(tok[2].c_str(), &end, 10);
      if (*end == '\0' && n > 200) line = "run " + tok[1] + " 200" + (tok.size() > 3 ? " " + tok[3] : "");
    }
    // Likewise 20 load increments and 1000 FIRE iterations per relaxation.
    const auto cap = [&](size_t k, long long most) {
      char* end = nullptr;
      const long long n = std::strtoll(tok[k].c_str(), &end, 10);
      if (*end == '\0' && n > most) tok[k] = std::to_string(most);
    };
    if (tok.size() >= 5 && tok[0] == "quasistatic") {
      cap(2, 20);
      cap(4, 1000);
    }
    if (tok.size() >= 3 && tok[0] == "minimize") cap(2, 1000);
    if (!tok.empty() && (tok[0] == "quasistatic" || tok[0] == "minimize")) {
      line.clear();
      for (const std::string& t : tok) line += t + " ";
    }
    lines.push_back(line);
  }
  culsm::Session s;
  s.options.quiet = true;
  s.options.backend = culsm::BackendChoice::cpu;
  s.options.threads = 1;
  try {
    culsm::execute_script(s, lines, "fuzz.in");
  } catch (const culsm::Error&) {
  }
  return 0;
}
