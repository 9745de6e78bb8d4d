// culsm: command line entry point. Exit codes are documented in culsm_src/README.md.
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "app/ensemble.hpp"
#include "app/session.hpp"
#include "backend/backend.hpp"
#include "io/errors.hpp"
#include "version.hpp"

namespace {

constexpr const char* kHelp =
    "usage: culsm [options] [SCRIPT]     (reads the script from standard input without SCRIPT)\n"
    "\n"
    "CuLSM: lattice spring model engine (velocity Verlet, breakable linear springs).\n"
    "\n"
    "options:\n"
    "  --backend auto|cpu|cuda  where to run (auto: CUDA when a GPU is present)\n"
    "  --threads N              OpenMP threads of the CPU backend (default: one per 2048 particles,\n"
    "                           at most OMP_NUM_THREADS or all cores; results do not depend on it)\n"
    "  --step auto|two-pass|fused|persistent|resident|cluster  the time step's kernels (same\n"
    "                           bits; auto: the backend's faster one: two-pass on the CPU; on\n"
    "                           CUDA resident where it fits, else fused where every spring of a\n"
    "                           type shares K, R0, RC; persistent: a batch of steps in one kernel;\n"
    "                           resident: persistent with each particle's state in registers,\n"
    "                           float64 scenes the card holds at once on 1-8 threads per\n"
    "                           particle (else persistent); cluster: resident in one thread-block\n"
    "                           cluster with the positions in its shared memory, float64 scenes\n"
    "                           of up to 12,288 particles on sm_90 and later (else resident); the\n"
    "                           CPU runs all four as fused)\n"
    "  --lanes auto|1|2|4|8     threads per particle of the resident step, at most (same bits;\n"
    "                           auto: the most that keep its grid to 3 blocks per SM)\n"
    "  --precision float64|mixed  storage of the time step (default float64). mixed: float32\n"
    "                           displacements over float32 reference positions re-taken every\n"
    "                           1000 steps, and float32 velocities; float64 arithmetic; fused\n"
    "                           step only; outputs and checkpoints stay float64\n"
    "  --ensemble LIST          run the scripts listed in LIST (one per line) as one ensemble:\n"
    "                           packed onto one backend, each with its own outputs, bitwise as\n"
    "                           if run alone; exit code of the first failed scene\n"
    "  --quiet                  no thermo table on stdout\n"
    "  --progress               progress bar on stderr even when it is not a terminal\n"
    "  --version                print version, commit and available backends\n"
    "  --help                   this text\n"
    "\n"
    "exit codes: 0 ok, 1 usage, 2 input error (FILE:LINE: message), 3 numerical instability,\n"
    "            4 I/O error, 5 scene does not fit in memory, 6 GPU error\n";

[[noreturn]] void usage_error(const std::string& msg) {
  std::fprintf(stderr, "culsm: %s (see culsm --help)\n", msg.c_str());
  std::exit(culsm::kExitUsage);
}

culsm::Options parse_options(int argc, char** argv) {
  culsm::Options opt;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    auto value = [&]() -> std::string {
      if (k + 1 >= argc) usage_error(a + " needs a value");
      return argv[++k];
    };
    if (a == "--help" || a == "-h") {
      std::fputs(kHelp, stdout);
      std::exit(0);
    } else if (a == "--version") {
      std::printf("culsm %s (commit %s)\nbackends: cpu%s\n", CULSM_VERSION, CULSM_GIT_COMMIT,
                  culsm::cuda_compiled() ? " cuda" : "");
      if (culsm::cuda_compiled()) std::printf("cuda devices: %d\n", culsm::cuda_device_count());
      std::exit(0);
    } else if (a == "--backend") {
      const std::string b = value();
      if (b == "auto") opt.backend = culsm::BackendChoice::automatic;
      else if (b == "cpu") opt.backend = culsm::BackendChoice::cpu;
      else if (b == "cuda") opt.backend = culsm::BackendChoice::cuda;
      else usage_error("--backend must be auto, cpu or cuda");
    } else if (a == "--threads") {
      const std::string t = value();
      char* end = nullptr;
      const long n = std::strtol(t.c_str(), &end, 10);
      if (*end != '\0' || n < 1 || n > 4096) usage_error("--threads needs a positive integer");
      opt.threads = static_cast<int>(n);
    } else if (a == "--step") {
      const std::string st = value();
      if (st == "auto") opt.step = culsm::StepChoice::automatic;
      else if (st == "two-pass") opt.step = culsm::StepChoice::two_pass;
      else if (st == "fused") opt.step = culsm::StepChoice::fused;
      else if (st == "persistent") opt.step = culsm::StepChoice::persistent;
      else if (st == "resident") opt.step = culsm::StepChoice::resident;
      else if (st == "cluster") opt.step = culsm::StepChoice::cluster;
      else usage_error("--step must be auto, two-pass, fused, persistent, resident or cluster");
    } else if (a == "--lanes") {
      const std::string l = value();
      if (l == "auto") opt.lanes = 0;
      else if (l == "1" || l == "2" || l == "4" || l == "8") opt.lanes = std::stoi(l);
      else usage_error("--lanes must be auto, 1, 2, 4 or 8");
    } else if (a == "--precision") {
      const std::string pr = value();
      if (pr == "float64") opt.precision = culsm::Precision::float64;
      else if (pr == "mixed") opt.precision = culsm::Precision::mixed;
      else usage_error("--precision must be float64 or mixed");
    } else if (a == "--ensemble") {
      opt.ensemble = value();
    } else if (a == "--quiet") {
      opt.quiet = true;
    } else if (a == "--progress") {
      opt.progress = true;
    } else if (!a.empty() && a[0] == '-') {
      usage_error("unknown option " + a);
    } else if (opt.script.empty()) {
      opt.script = a;
    } else {
      usage_error("more than one script given");
    }
  }
  if (!opt.ensemble.empty() && !opt.script.empty()) usage_error("--ensemble LIST takes no SCRIPT");
  if (opt.precision == culsm::Precision::mixed && opt.step == culsm::StepChoice::two_pass)
    usage_error("--precision mixed runs on the fused step, not --step two-pass");
  return opt;
}

std::vector<std::string> read_lines(std::istream& in) {
  std::vector<std::string> lines;
  std::string s;
  while (std::getline(in, s)) lines.push_back(s);
  return lines;
}

}  // namespace

int main(int argc, char** argv) {
  culsm::Session session;
  session.options = parse_options(argc, argv);
  // the CUDA context comes up while the script reads and bonds its input; every return waits
  // for it (finish_cuda_initialisation says why)
  if (session.options.backend != culsm::BackendChoice::cpu) culsm::start_cuda_initialisation();
  struct WaitForCuda {
    ~WaitForCuda() { culsm::finish_cuda_initialisation(); }
  } wait_for_cuda;
  try {
    if (!session.options.ensemble.empty()) return culsm::run_ensemble(session.options, session.options.ensemble);
    std::vector<std::string> lines;
    std::string name = "<stdin>";
    if (session.options.script.empty()) {
      lines = read_lines(std::cin);
    } else {
      std::ifstream in(session.options.script);
      if (!in) throw culsm::InputError(session.options.script + ": cannot open script: " + std::strerror(errno));
      lines = read_lines(in);
      name = session.options.script;
    }
    culsm::execute_script(session, lines, name);
  } catch (const culsm::Error& e) {
    std::fflush(stdout);
    std::fprintf(stderr, "culsm: error: %s\n", e.what());
    return e.code();
  } catch (const std::bad_alloc&) {
    std::fflush(stdout);
    std::fprintf(stderr, "culsm: error: out of host memory\n");
    return culsm::kExitResource;
  }
  return 0;
}
