// The sums behind an output's diagnostics (src/diagnostics.hpp: mass, momentum, energy, density
// spread, extent, particles past a wall), taken where the state lives: the CPU backend over its host
// arrays, the CUDA backend on the card (kernels/cuda/state_sums.cu), so that an output that writes
// no snapshot moves a few hundred bytes instead of the whole state. Both add each particle's terms
// with addParticle below; the sums differ between backends (and rank counts) only in the order they
// are added in, a round-off.
#pragma once
#include <cstdint>

#include "hd.hpp"
#include "particle_code.hpp"
#include "particle_fields.hpp"
#include "particle_state.hpp"
#include "sph_params.hpp"

namespace ngrid {

// The walls a fluid particle may not cross: the box faces that carry a wall, as planes, and the
// solid blocks (at most kMaxWallSolids; a scene with more takes its diagnostics from the fetched
// state, Simulation::diagnostics). `active` false: nothing counts as crossed (the Mueller model, no scene).
constexpr int kMaxWallSolids = 32;

// Whether v lies strictly inside the block [lo, hi] (a solid's particles sit on its faces).
template <class Corner>
NGRID_HD bool insideBlock(const double v[3], const Corner& lo, const Corner& hi) {
  return v[0] > lo[0] && v[0] < hi[0] && v[1] > lo[1] && v[1] < hi[1] && v[2] > lo[2] && v[2] < hi[2];
}

// WallPlanes::crossedWall's answers: the six faces, then the solids.
constexpr int kEscapedSolid = 6, kEscapedWalls = 7;

struct WallPlanes {
  bool active = false;
  bool lower[3] = {false, false, false}, upper[3] = {false, false, false};
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  int solids = 0;
  double solidMin[kMaxWallSolids][3] = {}, solidMax[kMaxWallSolids][3] = {};

  // Which wall a fluid particle at x has crossed, and how deep (m, into *depth): the face whose plane
  // it lies furthest beyond (0 x-, 1 x+, 2 y-, 3 y+, 4 z-, 5 z+), else kEscapedSolid inside a solid
  // (depth: to the solid's nearest face), else -1 (depth 0).
  NGRID_HD int crossedWall(const Vec4& x, double* depth) const {
    *depth = 0;
    if (!active) return -1;
    const double v[3] = {x.x, x.y, x.z};
    int which = -1;
    for (int a = 0; a < 3; ++a) {
      if (lower[a] && v[a] < lo[a] && lo[a] - v[a] > *depth) *depth = lo[a] - v[a], which = 2 * a;
      if (upper[a] && v[a] > hi[a] && v[a] - hi[a] > *depth) *depth = v[a] - hi[a], which = 2 * a + 1;
    }
    if (which >= 0) return which;
    for (int b = 0; b < solids; ++b)
      if (insideBlock(v, solidMin[b], solidMax[b])) {
        double d = v[0] - solidMin[b][0];
        for (int a = 0; a < 3; ++a) {
          d = v[a] - solidMin[b][a] < d ? v[a] - solidMin[b][a] : d;
          d = solidMax[b][a] - v[a] < d ? solidMax[b][a] - v[a] : d;
        }
        *depth = d;
        return kEscapedSolid;
      }
    return -1;
  }
  // Whether a fluid particle at x has crossed one of them.
  NGRID_HD bool crossed(const Vec4& x) const {
    double depth;
    return crossedWall(x, &depth) >= 0;
  }
};

// Sums (added over particles and ranks) and tops (the largest, over particles and ranks). The
// particle mass multiplies the sums afterwards (src/diagnostics.cpp).
enum StateSum : int {
  kSumFluid,       // fluid particles taking part
  kSumMomentumX,   // sum of v (x, y, z)
  kSumMomentumY,
  kSumMomentumZ,
  kSumSpeed2,      // sum of |v|^2
  kSumHeight,      // sum of -g . (x - lo)
  kSumDensity,     // sum of (rho - rho0)
  kSumDensity2,    // sum of (rho - rho0)^2: about rho0, so that the spread does not cancel (rho ~ 1000, spread ~ 1)
  kSumEscaped,     // fluid particles past a wall (WallPlanes::crossed)
  kSumEscapedWall, // ... by the wall crossed (WallPlanes::crossedWall): kEscapedWalls sums from here
  kSumExcluded = kSumEscapedWall + kEscapedWalls,  // particles excluded from the run (kernels/excluded.hpp)
  kStateSums
};
enum StateTop : int {
  kTopNegDensity,  // -(the least density)
  kTopDensity,
  kTopX,           // the furthest fluid particle along x, y, z
  kTopY,
  kTopZ,
  kTopEscapeDepth, // the deepest a fluid particle lies past a wall (m; WallPlanes::crossedWall)
  kStateTops
};

struct StateSums {
  double sum[kStateSums] = {};
  double top[kStateTops];
  NGRID_HD StateSums() {
    for (int i = 0; i < kStateTops; ++i) top[i] = -__builtin_huge_val();
  }
  NGRID_HD void add(const StateSums& o) {
    for (int i = 0; i < kStateSums; ++i) sum[i] += o.sum[i];
    for (int i = 0; i < kStateTops; ++i) top[i] = o.top[i] > top[i] ? o.top[i] : top[i];  // a NaN never wins
  }
};

// One cell's share: nothing for boundary particles, fillers and excluded particles (which only count
// as excluded); a fluid particle's velocity, height, density and wall crossing.
NGRID_HD void addParticle(StateSums& s, const Vec4& x, const Vec4& v, std::uint32_t code, const SphParams& p,
                          const WallPlanes& w) {
  if (isExcluded(code)) s.sum[kSumExcluded] += 1.0;  // DualSPHysics leaves its excluded particles out of its sums too
  if (!isFluid(code, p)) return;
  s.sum[kSumFluid] += 1.0;
  s.sum[kSumMomentumX] += double(v.x);
  s.sum[kSumMomentumY] += double(v.y);
  s.sum[kSumMomentumZ] += double(v.z);
  s.sum[kSumSpeed2] += double(v.x) * v.x + double(v.y) * v.y + double(v.z) * v.z;
  s.sum[kSumHeight] -= double(p.gravity[0]) * (x.x - p.lo[0]) + double(p.gravity[1]) * (x.y - p.lo[1]) +
                       double(p.gravity[2]) * (x.z - p.lo[2]);
  const double rho = stateDensity(v);
  const double drho = rho - double(p.rho0);
  s.sum[kSumDensity] += drho;
  s.sum[kSumDensity2] += drho * drho;
  double depth;
  const int wall = w.crossedWall(x, &depth);
  if (wall >= 0) {
    s.sum[kSumEscaped] += 1.0;
    s.sum[kSumEscapedWall + wall] += 1.0;
  }
  const double t[kStateTops] = {-rho, rho, double(x.x), double(x.y), double(x.z), depth};
  // A NaN (a state gone bad between the checks) never wins, as std::max ignores it.
  for (int i = 0; i < kStateTops; ++i) s.top[i] = t[i] > s.top[i] ? t[i] : s.top[i];
}

}  // namespace ngrid
