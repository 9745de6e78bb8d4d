#include "model/stability.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace culsm {
namespace {

constexpr real kInf = std::numeric_limits<real>::infinity();
// Lanczos stops once the Ritz pair's residual is below this fraction of theta.
constexpr real kTolerance = 1e-10;
// Finite-precision Lanczos can put a Ritz value above the top eigenvalue by a few ulps of ||A||
// (Paige 1980); theta less this fraction of the Gershgorin bound is still a lower bound.
constexpr real kRoundoff = 1e-12;
// With a DT to decide, Lanczos stops once DT is outside the interval, but not before this many
// iterations: the upper end theta + r holds only once the Ritz vector is mostly made of the top of
// the spectrum (after one iteration theta is about the mean eigenvalue and theta + r far below the
// top); measured on a 1M-particle lattice the interval holds the converged value from 20 on.
constexpr int kMinIterations = 40;
// Reductions sum fixed blocks of particles in block order: the same bits for any thread count.
constexpr int64_t kBlock = 1024;

bool fully_prescribed(const System& sys, int64_t i) {
  const auto& pt = sys.ptypes[sys.type[i]];
  return pt.fixed[0] && pt.fixed[1] && (sys.dim == 2 || pt.fixed[2]);
}

int useful_threads(int requested, int64_t n) {
  if (requested > 0) return requested;
  return static_cast<int>(std::clamp<int64_t>(n / (4 * kBlock), 1, omp_get_max_threads()));
}

template <int D>
using Vec = std::array<std::vector<real>, D>;  // one array per component, as in System

// A = W H W applied matrix-free, W = 1/sqrt(m) per free component and 0 per prescribed one. Each
// particle gathers over its own springs, so no element is written by two threads and every sum
// has a fixed order (its slots, in spring order). The slots are ELLPACK-style and slot-major, as
// in model/topology.hpp, so the loop over particles vectorises; padding slots point at the
// particle itself with zero coefficients. With c = sqrt(K R0 / r) n (K - g = K R0 / r > 0),
//   H_s d = (c . d) c + g d.
template <int D>
struct Operator {
  int64_t n = 0;
  int width = 0;
  int threads = 1;
  Vec<D> w;
  std::vector<int32_t> nbr;            // width * n: slot k of particle i at k n + i
  std::array<std::vector<real>, D> c;  // width * n each
  std::vector<real> g;

  Operator(const System& sys, int requested_threads);
  // out[a][i - i0] = (A v)_{i,a} for i in [i0, i1), i1 - i0 <= kBlock, from z = W v.
  void apply(const Vec<D>& z, int64_t i0, int64_t i1, real (*out)[kBlock]) const;

 private:
  std::array<std::vector<real>, D + 1> spring_coefficients(const System& sys) const;
  void fill_slots(const System& sys, const std::array<std::vector<real>, D + 1>& cg);
};

template <int D>
Operator<D>::Operator(const System& sys, int requested_threads)
    : n(sys.n()), threads(useful_threads(requested_threads, sys.n())) {
  for (int a = 0; a < D; ++a) {
    w[a].resize(static_cast<size_t>(n));
    for (int64_t i = 0; i < n; ++i) {
      const ParticleType& pt = sys.ptypes[sys.type[i]];
      w[a][i] = pt.fixed[a] ? 0 : 1 / std::sqrt(pt.mass);
    }
  }
  fill_slots(sys, spring_coefficients(sys));
}

// c and g of every spring (both ends share them: H_s is even in n), in parallel over springs:
// H_s at the current positions, r capped at RC (a spring stretched beyond it is broken or
// disengaged, and engages again at most at RC). Coincident ends have no direction: K I, the
// Gershgorin form, bounds the stiffness in every direction.
template <int D>
std::array<std::vector<real>, D + 1> Operator<D>::spring_coefficients(const System& sys) const {
  const int64_t m = sys.m();
  std::array<std::vector<real>, D + 1> cg;
  for (auto& v : cg) v.resize(static_cast<size_t>(m));
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int64_t s = 0; s < m; ++s) {
    if (is_broken_for_good(sys.cutoff_code[s])) continue;
    real d[D], r2 = 0;
    for (int a = 0; a < D; ++a) {
      d[a] = sys.x[a][sys.sj[s]] - sys.x[a][sys.si[s]];
      r2 += d[a] * d[a];
    }
    const real k = sys.k[s], r = std::sqrt(r2), reff = std::min(r, std::sqrt(std::fabs(sys.cutoff_code[s])));
    const real scale = r > 0 ? std::sqrt(k * sys.r0[s] / reff) / r : 0;
    for (int a = 0; a < D; ++a) cg[a][s] = scale * d[a];
    cg[D][s] = r > 0 ? k * (1 - sys.r0[s] / reff) : k;
  }
  return cg;
}

// Slots in increasing spring index.
template <int D>
void Operator<D>::fill_slots(const System& sys, const std::array<std::vector<real>, D + 1>& cg) {
  std::vector<int32_t> degree(static_cast<size_t>(n), 0);
  for (int64_t s = 0; s < sys.m(); ++s) {
    if (is_broken_for_good(sys.cutoff_code[s])) continue;
    ++degree[sys.si[s]];
    ++degree[sys.sj[s]];
  }
  width = n > 0 ? *std::max_element(degree.begin(), degree.end()) : 0;
  const size_t slots = static_cast<size_t>(width) * n;
  nbr.resize(slots);
  for (int k = 0; k < width; ++k)
    for (int64_t i = 0; i < n; ++i) nbr[static_cast<size_t>(k) * n + i] = static_cast<int32_t>(i);
  for (int a = 0; a < D; ++a) c[a].assign(slots, 0);
  g.assign(slots, 0);
  std::fill(degree.begin(), degree.end(), 0);
  for (int64_t s = 0; s < sys.m(); ++s) {
    if (is_broken_for_good(sys.cutoff_code[s])) continue;
    const int32_t ends[2] = {sys.si[s], sys.sj[s]};
    for (int e = 0; e < 2; ++e) {
      const size_t slot = static_cast<size_t>(degree[ends[e]]++) * n + ends[e];
      nbr[slot] = ends[1 - e];
      for (int a = 0; a < D; ++a) c[a][slot] = cg[a][s];
      g[slot] = cg[D][s];
    }
  }
}

template <int D>
void Operator<D>::apply(const Vec<D>& z, int64_t i0, int64_t i1, real (*out)[kBlock]) const {
  const real* zc[D];
  for (int a = 0; a < D; ++a) {
    zc[a] = z[a].data();
    std::fill(out[a], out[a] + (i1 - i0), real(0));
  }
  for (int k = 0; k < width; ++k) {
    const size_t base = static_cast<size_t>(k) * n;
    const int32_t* nb = nbr.data() + base;
    const real* ck[D];
    for (int a = 0; a < D; ++a) ck[a] = c[a].data() + base;
    const real* gk = g.data() + base;
#pragma omp simd
    for (int64_t i = i0; i < i1; ++i) {
      const int64_t j = nb[i];
      real d[D], t = 0;
      for (int a = 0; a < D; ++a) {
        d[a] = zc[a][i] - zc[a][j];
        t += ck[a][i] * d[a];
      }
      for (int a = 0; a < D; ++a) out[a][i - i0] += t * ck[a][i] + gk[i] * d[a];
    }
  }
  for (int a = 0; a < D; ++a)
    for (int64_t i = i0; i < i1; ++i) out[a][i - i0] *= w[a][i];
}

// Sum of body(i0, i1) over the fixed blocks of particles, in block order.
template <typename Body>
real blocked(int64_t n, int threads, Body body) {
  const int64_t nblocks = (n + kBlock - 1) / kBlock;
  std::vector<real> partial(static_cast<size_t>(nblocks), 0);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int64_t b = 0; b < nblocks; ++b) partial[b] = body(b * kBlock, std::min(n, (b + 1) * kBlock));
  real total = 0;
  for (const real p : partial) total += p;
  return total;
}

// Sum of term(i) over [i0, i1) in kLanes interleaved partial sums added in a fixed order: the
// loop vectorises (one running sum would chain every addition) and every run sums alike.
constexpr int kLanes = 4;
template <typename Term>
real lane_sum(int64_t i0, int64_t i1, Term term) {
  real acc[kLanes] = {};
  int64_t i = i0;
  for (; i + kLanes <= i1; i += kLanes)
    for (int l = 0; l < kLanes; ++l) acc[l] += term(i + l);
  for (; i < i1; ++i) acc[0] += term(i);
  return (acc[0] + acc[1]) + (acc[2] + acc[3]);
}

// A fixed start vector: splitmix64 of (index, component) in [-1, 1), zero on prescribed components.
real start_value(uint64_t key) {
  uint64_t h = key + 0x9e3779b97f4a7c15ull;
  h = (h ^ (h >> 30)) * 0xbf58476d1ce4e5b9ull;
  h = (h ^ (h >> 27)) * 0x94d049bb133111ebull;
  h ^= h >> 31;
  return static_cast<real>(h >> 11) * 0x1.0p-52 - 1;
}

// Number of eigenvalues of the symmetric tridiagonal T (diagonal a, off-diagonal b) below x.
int count_below(const std::vector<real>& a, const std::vector<real>& b, real x, real pivmin) {
  int count = 0;
  real q = 1;
  for (size_t i = 0; i < a.size(); ++i) {
    q = a[i] - x - (i > 0 ? b[i - 1] * b[i - 1] / q : 0);
    if (std::fabs(q) < pivmin) q = -pivmin;
    count += q < 0;
  }
  return count;
}

// Largest eigenvalue of T by bisection on Sturm counts; the lower end of the final bracket.
real top_eigenvalue(const std::vector<real>& a, const std::vector<real>& b) {
  real lo = kInf, hi = -kInf;
  for (size_t i = 0; i < a.size(); ++i) {
    const real r = (i > 0 ? std::fabs(b[i - 1]) : 0) + (i < b.size() ? std::fabs(b[i]) : 0);
    lo = std::min(lo, a[i] - r);
    hi = std::max(hi, a[i] + r);
  }
  const real pivmin = std::numeric_limits<real>::min() / std::numeric_limits<real>::epsilon() +
                      std::numeric_limits<real>::epsilon() * std::max(std::fabs(lo), std::fabs(hi));
  const int k = static_cast<int>(a.size());
  for (int it = 0; it < 200 && hi - lo > 4 * std::numeric_limits<real>::epsilon() * std::fabs(hi); ++it) {
    const real mid = 0.5 * (lo + hi);
    (count_below(a, b, mid, pivmin) == k ? hi : lo) = mid;
  }
  return lo;
}

// |last component| of T's unit eigenvector for eigenvalue theta: two steps of inverse iteration,
// each a tridiagonal solve with partial pivoting (LAPACK dgtsv).
real last_component(const std::vector<real>& a, const std::vector<real>& b, real theta) {
  const size_t k = a.size();
  if (k == 1) return 1;
  real norm = 0;
  for (size_t i = 0; i < k; ++i) norm = std::max(norm, std::fabs(a[i]) + (i < k - 1 ? std::fabs(b[i]) : 0));
  const real tiny = std::numeric_limits<real>::epsilon() * std::max(norm, std::numeric_limits<real>::min());
  std::vector<real> x(k, 1);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<real> d(k), du(b), dl(b), du2(k, 0);
    for (size_t i = 0; i < k; ++i) d[i] = a[i] - theta;
    for (size_t i = 0; i + 1 < k; ++i) {
      if (std::fabs(d[i]) >= std::fabs(dl[i])) {
        if (std::fabs(d[i]) < tiny) d[i] = tiny;
        const real f = dl[i] / d[i];
        d[i + 1] -= f * du[i];
        x[i + 1] -= f * x[i];
      } else {
        const real f = d[i] / dl[i];
        d[i] = dl[i];
        const real t = d[i + 1];
        d[i + 1] = du[i] - f * t;
        if (i + 2 < k) {
          du2[i] = du[i + 1];
          du[i + 1] = -f * du2[i];
        }
        du[i] = t;
        const real xt = x[i];
        x[i] = x[i + 1];
        x[i + 1] = xt - f * x[i + 1];
      }
    }
    if (std::fabs(d[k - 1]) < tiny) d[k - 1] = tiny;
    x[k - 1] /= d[k - 1];
    x[k - 2] = (x[k - 2] - du[k - 2] * x[k - 1]) / d[k - 2];
    for (size_t i = k - 2; i-- > 0;) x[i] = (x[i] - du[i] * x[i + 1] - du2[i] * x[i + 2]) / d[i];
    real s = 0;
    for (const real v : x) s += v * v;
    s = std::sqrt(s);
    for (real& v : x) v /= s;
  }
  return std::fabs(x[k - 1]);
}

// Plain Lanczos (Paige's ordering: w = A v_j - beta v_{j-1}, alpha = w . v_j, w -= alpha v_j)
// without reorthogonalisation: lost orthogonality only repeats converged Ritz values ("ghosts"),
// it never moves the largest one above the top eigenvalue (beyond kRoundoff), and it keeps the
// memory at four vectors (a basis of 100 vectors at 1M particles would be 1.6 GB).
template <int D>
SharpEstimate lanczos(const System& sys, real gershgorin, real dt, int requested_threads, int max_iterations) {
  const Operator<D> op(sys, requested_threads);
  const int64_t n = op.n;
  const int threads = op.threads;
  // The Lanczos vectors are kept unnormalised, v_j = scale u and v_{j-1} = prev_scale prev, so
  // that normalising costs no pass of its own.
  Vec<D> prev, u, y, z;
  for (int a = 0; a < D; ++a)
    for (auto* v : {&prev[a], &u[a], &y[a], &z[a]}) v->assign(static_cast<size_t>(n), 0);
  real norm2 = blocked(n, threads, [&](int64_t i0, int64_t i1) {
    real s = 0;
    for (int a = 0; a < D; ++a)
      for (int64_t i = i0; i < i1; ++i) {
        u[a][i] = op.w[a][i] > 0 ? start_value(static_cast<uint64_t>(i) * D + a) : 0;
        z[a][i] = op.w[a][i] * u[a][i];
        s += u[a][i] * u[a][i];
      }
    return s;
  });
  SharpEstimate est;
  if (norm2 == 0) {  // nothing is free to move
    est.converged = true;
    return est;
  }
  const real slack = kRoundoff * gershgorin;
  std::vector<real> alphas, betas;
  real beta = 0;
  real prev_scale = 0;
  for (int it = 1; it <= max_iterations; ++it) {
    const real scale = 1 / std::sqrt(norm2), back = beta * prev_scale;
    // y = A v_j - beta_{j-1} v_{j-1}, alpha = y . v_j
    const real alpha = blocked(n, threads, [&](int64_t i0, int64_t i1) {
      real av[D][kBlock], s = 0;
      op.apply(z, i0, i1, av);
      for (int a = 0; a < D; ++a) {
        real* ya = y[a].data();
        const real *pa = prev[a].data(), *ua = u[a].data(), *aa = av[a];
        s += lane_sum(i0, i1, [=](int64_t i) {
          ya[i] = scale * aa[i - i0] - back * pa[i];
          return ya[i] * (scale * ua[i]);
        });
      }
      return s;
    });
    // y -= alpha v_j: the next Lanczos vector, unnormalised, and z = W y for the next product.
    norm2 = blocked(n, threads, [&](int64_t i0, int64_t i1) {
      real s = 0;
      for (int a = 0; a < D; ++a) {
        real *ya = y[a].data(), *za = z[a].data();
        const real *ua = u[a].data(), *wa = op.w[a].data();
        s += lane_sum(i0, i1, [=](int64_t i) {
          ya[i] -= alpha * (scale * ua[i]);
          za[i] = wa[i] * ya[i];
          return ya[i] * ya[i];
        });
      }
      return s;
    });
    std::swap(prev, u);
    std::swap(u, y);
    prev_scale = scale;
    beta = std::sqrt(norm2);
    alphas.push_back(alpha);
    const real theta = top_eigenvalue(alphas, betas);
    const real residual = beta * last_component(alphas, betas, theta);
    est.iterations = it;
    est.lambda_lo = std::max<real>(0, theta - slack);
    est.lambda_hi = std::max(est.lambda_lo, std::min(gershgorin, theta + residual + slack));
    // beta ~ 0: the Krylov space is invariant and theta an eigenvalue of A itself.
    est.converged = residual <= kTolerance * std::fabs(theta) || beta <= kRoundoff * gershgorin;
    const bool decided = dt > 0 && it >= kMinIterations && (dt > est.dt_unstable() || dt < est.dt_stable());
    if (est.converged || decided) break;
    betas.push_back(beta);
  }
  return est;
}

real two_over_sqrt(real lambda) { return lambda > 0 ? 2 / std::sqrt(lambda) : kInf; }

}  // namespace

real SharpEstimate::dt_unstable() const { return two_over_sqrt(lambda_lo); }
real SharpEstimate::dt_stable() const { return two_over_sqrt(lambda_hi); }

StabilityEstimate estimate_stability(const System& sys) {
  std::vector<real> row(static_cast<size_t>(sys.n()), 0);
  for (int64_t s = 0; s < sys.m(); ++s) {
    if (is_broken_for_good(sys.cutoff_code[s])) continue;
    const int32_t i = sys.si[s], j = sys.sj[s];
    const real mi = sys.ptypes[sys.type[i]].mass, mj = sys.ptypes[sys.type[j]].mass;
    const real cross = sys.k[s] / std::sqrt(mi * mj);
    row[i] += sys.k[s] / mi + cross;
    row[j] += sys.k[s] / mj + cross;
  }
  real bound = 0;
  for (int64_t i = 0; i < sys.n(); ++i)
    if (!fully_prescribed(sys, i)) bound = std::max(bound, row[i]);
  StabilityEstimate e;
  e.omega_max = std::sqrt(bound);
  e.dt_max = two_over_sqrt(bound);
  return e;
}

SharpEstimate sharp_stability(const System& sys, real gershgorin, real dt, int threads, int max_iterations) {
  if (gershgorin <= 0) {
    SharpEstimate e;
    e.converged = true;
    return e;
  }
  return sys.dim == 2 ? lanczos<2>(sys, gershgorin, dt, threads, max_iterations)
                      : lanczos<3>(sys, gershgorin, dt, threads, max_iterations);
}

}  // namespace culsm
