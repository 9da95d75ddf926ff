// Helpers of the GPU tests: they fail (never skip) when no GPU is present, since they only run
// under `ctest -L gpu` on a machine with one.
#pragma once
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <string>

#include "kernels/cuda/cuda_backend.hpp"
#include "kernels/host_state.hpp"
#include "kernels/particle_code.hpp"

namespace ngrid::gputest {

class GpuTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_GT(cuda::deviceCount(), 0) << "the gpu tests need a CUDA device: " << cuda::deviceError();
  }
};

inline std::uint32_t bits(float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}

inline bool sameBits(const Vec4& a, const Vec4& b) { return std::memcmp(&a, &b, sizeof(Vec4)) == 0; }

// Each particle's position (and .w) by its id.
inline std::map<std::uint32_t, Vec4> positionsById(const HostState& s) {
  std::map<std::uint32_t, Vec4> out;
  for (std::size_t c = 0; c < s.size(); ++c) out[s.id[c]] = s.posp[c];
  return out;
}

// First cell where two states differ in any bit (posp, veld, id, and the Verlet memory), or -1; 0
// when their sizes, counts or Verlet memories do not match.
inline long long firstDifference(const HostState& a, const HostState& b) {
  if (a.size() != b.size() || a.dims != b.dims || a.nReal != b.nReal || a.nBound != b.nBound ||
      a.withPrev != b.withPrev || a.prev.size() != b.prev.size())
    return 0;
  for (std::size_t c = 0; c < a.size(); ++c)
    if (!sameBits(a.posp[c], b.posp[c]) || !sameBits(a.veld[c], b.veld[c]) || a.id[c] != b.id[c] ||
        (a.withPrev && !sameBits(a.prev[c], b.prev[c])))
      return (long long)c;
  return -1;
}

inline std::string describeCell(const HostState& s, long long c) {
  if (c < 0 || std::size_t(c) >= s.size()) return "(none)";
  const Vec4 p = s.posp[c], v = s.veld[c];
  char buf[512];
  int n = std::snprintf(buf, sizeof buf,
                        "cell %lld of %zu (nReal %u, nBound %u, dims %dx%dx%d): id %u pos (%.9g, %.9g, %.9g) p %.9g "
                        "vel (%.9g, %.9g, %.9g) rho %.9g",
                        c, s.size(), s.nReal, s.nBound, s.dims.nx, s.dims.ny, s.dims.nz, s.id[c], p.x, p.y, p.z, p.w,
                        v.x, v.y, v.z, v.w);
  if (s.withPrev && std::size_t(c) < s.prev.size() && n > 0 && std::size_t(n) < sizeof buf) {
    const Vec4 m = s.prev[c];
    std::snprintf(buf + n, sizeof buf - std::size_t(n), " prev (%.9g, %.9g, %.9g, %.9g)", m.x, m.y, m.z, m.w);
  } else if (!s.withPrev && n > 0 && std::size_t(n) < sizeof buf) {
    std::snprintf(buf + n, sizeof buf - std::size_t(n), " (no Verlet memory)");
  }
  return buf;
}

#define EXPECT_SAME_STATE(a, b)                                                                            \
  do {                                                                                                     \
    const long long d_ = ::ngrid::gputest::firstDifference((a), (b));                                      \
    EXPECT_EQ(d_, -1) << "first difference at " << ::ngrid::gputest::describeCell((a), d_) << "\n vs     " \
                      << ::ngrid::gputest::describeCell((b), d_);                                          \
  } while (0)

// Whether every active particle's position, pressure, velocity and density are finite.
inline bool allFinite(const HostState& s) {
  for (std::size_t c = 0; c < s.size(); ++c)
    if (isActive(s.id[c], s.nReal)) {
      const Vec4 p = s.posp[c], v = s.veld[c];
      for (float f : {p.x, p.y, p.z, p.w, v.x, v.y, v.z, v.w})
        if (!std::isfinite(f)) return false;
    }
  return true;
}

// The fast build's position check of one particle: over the three axes, the largest |a - b| over the
// tolerance of 8 ulps of a's coordinate, plus rel times the step's displacement |a - x0|, plus floor (m).
inline double positionErrorOverTolerance(const Vec4& a, const Vec4& b, const Vec4& x0, double rel, double floor) {
  const float pa[3] = {a.x, a.y, a.z}, pb[3] = {b.x, b.y, b.z}, q0[3] = {x0.x, x0.y, x0.z};
  double worst = 0;
  for (int ax = 0; ax < 3; ++ax) {
    const double ulp = std::nextafter(std::fabs(pa[ax]), INFINITY) - std::fabs(pa[ax]);
    const double tol = 8.0 * ulp + rel * std::fabs(double(pa[ax]) - q0[ax]) + floor;
    worst = std::max(worst, std::fabs(double(pa[ax]) - pb[ax]) / tol);
  }
  return worst;
}

// The state with every fluid particle moved by up to `fraction` spacings on each axis (fixed seed); the
// boundary particles and the Verlet memory as they are: the passes then sort for real.
inline HostState jitteredFluid(HostState s, double spacing, unsigned seed, float fraction = 0.2f) {
  std::mt19937 rng(seed);
  const float a = fraction * float(spacing);
  std::uniform_real_distribution<float> d(-a, a);
  for (std::size_t c = 0; c < s.size(); ++c)
    if (s.id[c] < s.nFluid()) s.posp[c].x += d(rng), s.posp[c].y += d(rng), s.posp[c].z += d(rng);
  return s;
}

// GTEST_SKIP returns from the function it is written in: a macro, so that the test itself ends.
#define SKIP_UNLESS_REPRODUCIBLE(what)                                                                  \
  do {                                                                                                  \
    if (!::ngrid::cuda::reproducibleBuild())                                                            \
      GTEST_SKIP() << "SKIPPED (fast build): " << (what)                                                \
                   << " holds only in the reproducible build (configure with -DNGRID_REPRODUCIBLE=ON); " \
                      "the fast build is compared within tolerances by the FastBuild tests";            \
  } while (0)

// A grid of random lines for the sorting passes: keys drawn from a few values (ties broken by
// id), signed zeros among them, and fillers (+inf keys, ids >= nReal) scattered at random. withPrev:
// every cell also carries a Verlet memory of random values (WCSPH's), which must move with it.
inline HostState randomGrid(GridDims d, std::uint32_t seed, double fillerFraction = 0.05, int distinctKeys = 64,
                            bool withPrev = false) {
  std::mt19937 rng(seed);
  HostState s;
  s.dims = d;
  s.withPrev = withPrev;
  const std::size_t n = d.cells();
  s.resize(n);
  const std::size_t fillers = std::size_t(double(n) * fillerFraction);
  s.nReal = std::uint32_t(n - fillers);
  for (std::size_t c = 0; c < n; ++c) s.id[c] = std::uint32_t(c);
  std::shuffle(s.id.begin(), s.id.end(), rng);
  std::uniform_int_distribution<int> key(-distinctKeys / 2, distinctKeys / 2);
  std::uniform_real_distribution<float> any(-1.0f, 1.0f);
  const float inf = std::numeric_limits<float>::infinity();
  for (std::size_t c = 0; c < n; ++c) {
    if (!isActive(s.id[c], s.nReal)) {
      s.posp[c] = {inf, inf, inf, 0.0f};
      s.veld[c] = {0.0f, 0.0f, 0.0f, 0.0f};
      continue;
    }
    float k[3];
    for (float& v : k) {
      const int q = key(rng);
      v = q == 0 ? ((rng() & 1) ? -0.0f : 0.0f) : 0.01f * float(q);
    }
    s.posp[c] = {k[0], k[1], k[2], any(rng)};
    s.veld[c] = {any(rng), any(rng), any(rng), 1000.0f + any(rng)};
  }
  if (withPrev)
    for (auto& m : s.prev) m = {any(rng), any(rng), any(rng), 1000.0f + any(rng)};
  return s;
}

}  // namespace ngrid::gputest
