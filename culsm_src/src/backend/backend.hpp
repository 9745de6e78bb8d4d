// The interface every backend implements. Backends differ only in how they loop: the physics
// (physics/*.hpp) and the data layout (backend/kernel_data.hpp) are shared. Host code never sees
// CUDA syntax.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "model/system.hpp"
#include "physics/fire.hpp"

namespace culsm {

// Which step a backend runs (kernel_data.hpp): all give the same bits, they differ in speed.
// automatic: the backend's faster one (CPU: two-pass; CUDA: fused where the springs allow it,
// resident where that fits, else fused). persistent: the fused step with a whole batch in one
// cooperative CUDA kernel (a grid-wide barrier between steps instead of a launch per step); on
// the CPU it is the fused step. resident: the persistent batch with each particle's state held
// in registers across the batch (float64, 1-8 threads per particle: --lanes; anything else
// runs persistent); on the CPU it is the fused step. cluster: the resident batch in one thread-block
// cluster (CUDA sm_90+, positions in distributed shared memory, up to 12,288 particles; anything
// else runs resident); on the CPU it is the fused step.
enum class StepChoice { automatic, two_pass, fused, persistent, resident, cluster };

// Storage precision of the step (kernel_data.hpp): float64, or float32 displacements and
// velocities over float32 reference positions, with float64 arithmetic (fused step only).
enum class Precision { float64, mixed };

struct RunParams {
  real dt = 0;
  real damping = 0;  // fix viscous gamma
};

// A contiguous part of the loaded system that no spring leaves: one scene of a packed ensemble
// (app/ensemble.cpp), or everything. Particles [p0, p0 + n), springs [s0, s0 + m) in the
// backends' spring order (by lower end, so a closed part's springs are contiguous), particle
// types t0 + 1 .. t0 + ntypes.
struct Segment {
  int64_t p0 = 0, n = 0;
  int64_t s0 = 0, m = 0;
  int t0 = 0, ntypes = 0;
};

// Quantities of one segment, reduced in a fixed order that depends only on the segment: a
// segment of a packed system gives the same bits as the same scene loaded alone.
struct Observation {
  real pe = 0;
  real ke = 0;
  int64_t intact = 0;  // springs engaged at the current positions
  int64_t broken = 0;  // the rest: broken for good, or reversible and beyond RC now
  // Per particle type of the segment (index 0 unused): the sum of the spring forces on the type's
  // particles, and the position of its fix anchor.
  std::vector<std::array<real, 3>> reaction;
  std::vector<std::array<real, 3>> anchor;
};

// One FIRE minimisation (physics/fire.hpp): stop at a largest free-particle force <= ftol, a
// relative energy change < etol (0: off), or after maxiter iterations.
struct MinimizeRequest {
  FireParams fire;
  real ftol = 0, etol = 0;
  int64_t maxiter = 0;
};

struct MinimizeResult {
  int64_t iterations = 0;
  FireStop stop = FireStop::running;
  real fmax = 0;    // largest force on a free particle at the end
  real energy = 0;  // spring energy at the end (the equilibrium law's)
};

// Which springs beyond their limit a relaxed state loses: the most overstretched one (largest
// r^2 / RC^2; ties to the first in the backend's spring order), or all of them.
enum class BreakPolicy { one, all };

// A device-to-host copy that may still be in flight; wait() returns once the bytes have landed.
class PendingCopy {
 public:
  virtual ~PendingCopy() = default;
  virtual void wait() = 0;
};

// Host memory a backend copies into directly (CUDA: page-locked, so the copy is asynchronous).
class HostBuffer {
 public:
  virtual ~HostBuffer() = default;
  real* data() const { return data_; }
  size_t size() const { return size_; }

 protected:
  real* data_ = nullptr;
  size_t size_ = 0;
};

class Backend {
 public:
  virtual ~Backend() = default;
  virtual std::string describe() const = 0;
  // After load: where the scene lives and how much memory it takes there ("" when nothing to say).
  virtual std::string memory_report() const { return ""; }
  // Copies state, topology and parameters in. Called again whenever the host state changed.
  virtual void load(const System& sys) = 0;
  // Prepares for a run. When the loaded forces are not valid (fresh input, changed parameters),
  // evaluates forces at the current state with the breaking rule, as LAMMPS does at setup.
  virtual void setup(const RunParams& params) = 0;
  // N complete velocity Verlet steps.
  virtual void advance(int64_t nsteps) = 0;
  // Copies positions, velocities, forces and spring states back.
  virtual void fetch(System& sys) = 0;
  // The whole loaded system as one segment.
  virtual Segment whole() const = 0;
  virtual std::vector<Observation> observe(const std::vector<Segment>& parts) = 0;
  // count reals of host memory for copy_motion.
  virtual std::unique_ptr<HostBuffer> host_buffer(size_t count);
  // Enqueues a copy of the part's current positions and then velocities (D components of
  // part.n values each, component-major) into out, which holds 2 D part.n reals. The steps
  // advanced afterwards do not change what lands; the host may go on before it has (wait on the
  // result).
  virtual std::unique_ptr<PendingCopy> copy_motion(real* out, const Segment& part) = 0;
  // Per-particle virial (physics/virial.hpp) of the part's particles, Voigt order.
  virtual void stress(std::array<std::vector<real>, 6>& out, const Segment& part) = 0;
  // Index of the first particle with a non-finite position or velocity, or one moving faster than
  // the longest spring cutoff per step (FlatModel::runaway_v2); -1 when there is none.
  virtual int64_t first_unstable() = 0;
  // What the time loop asks at every output event (app/group_run.cpp): the first unstable
  // particle and, only where there is none, the observations of `parts` (which may be empty).
  // The default asks first_unstable() and then observe(); the CUDA backend answers both with one
  // launch, two copies and one synchronisation (it took 6, 4 and 2), which were most of a thermo
  // row's cost on a GPU.
  struct Inspection {
    int64_t first_unstable = -1;
    std::vector<Observation> observations;  // one per part; empty when first_unstable >= 0
  };
  virtual Inspection inspect(const std::vector<Segment>& parts);

  // Quasi-static loading (app/quasistatic.cpp). Relaxes the free particles to mechanical
  // equilibrium; velocities are zero when it returns and the stored forces are the
  // minimiser's (prescribed components zeroed), so a later run re-evaluates them.
  virtual MinimizeResult minimize(const MinimizeRequest& request) = 0;
  // Breaks springs beyond their limit at the current positions by the policy; returns how many.
  virtual int64_t break_overstretched(BreakPolicy policy) = 0;
  // A load increment (kernel_data.hpp, increment_body): prescribed components move by dload times
  // their velocity, free ones by the secant predictor when the loaded system has a previous
  // increment (System::x_prev, copied in by load and back by fetch).
  virtual void load_increment(real dload) = 0;
  // The next increment starts without extrapolation (after one that broke springs).
  virtual void forget_increment() = 0;
};

std::unique_ptr<Backend> make_cpu_backend(int threads, StepChoice step = StepChoice::automatic,
                                          Precision precision = Precision::float64);

// CUDA backend (backend/cuda/); only when the engine was built with CUDA.
bool cuda_compiled();
// Number of usable CUDA devices (0 without a driver or a GPU).
int cuda_device_count();
// Brings up the CUDA driver and the primary context on a thread (a few hundred milliseconds),
// so that it overlaps reading and bonding the input; cuda_device_count() waits for it. A no-op
// without CUDA or when called again.
void start_cuda_initialisation();
// Waits for that thread. Call it before the process exits: a run refused before its first step
// exits within milliseconds, and exit handlers that tear the CUDA runtime down while the thread
// is still creating the context deadlock (seen on an H100: about half of such runs hung).
void finish_cuda_initialisation();
// lanes: threads per particle of the resident step, at most (1, 2, 4 or 8; 0: automatic).
std::unique_ptr<Backend> make_cuda_backend(StepChoice step = StepChoice::automatic,
                                           Precision precision = Precision::float64, int lanes = 0);

}  // namespace culsm
