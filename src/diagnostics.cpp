#include "diagnostics.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace ngrid {

const char* escapedWallName(int w) {
  static const char* names[kEscapedWalls] = {"x-", "x+", "y-", "y+", "z-", "z+", "solids"};
  return w >= 0 && w < kEscapedWalls ? names[w] : "?";
}

bool wallPlanesOf(const Scene* scene, WallPlanes& w) {
  w = WallPlanes{};
  if (!scene || scene->model != kModelWcsph) return true;
  w.active = true;
  // Face 2a is axis a's lower, 2a + 1 its upper (WallPlanes::crossedWall's numbering).
  for (const std::string& f : scene->boundaryFaces)
    for (int a = 0; a < 3; ++a) {
      w.lower[a] = w.lower[a] || f == escapedWallName(2 * a);
      w.upper[a] = w.upper[a] || f == escapedWallName(2 * a + 1);
    }
  for (int a = 0; a < 3; ++a) {
    w.lo[a] = scene->boxMin[a];
    w.hi[a] = scene->boxMax[a];
  }
  w.solids = int(std::min(scene->solids.size(), std::size_t(kMaxWallSolids)));
  for (int b = 0; b < w.solids; ++b)
    for (int a = 0; a < 3; ++a) {
      w.solidMin[b][a] = scene->solids[std::size_t(b)].min[a];
      w.solidMax[b][a] = scene->solids[std::size_t(b)].max[a];
    }
  return scene->solids.size() <= std::size_t(kMaxWallSolids);
}

Diagnostics diagnosticsFromSums(const StateSums& s, const SphParams& p) {
  Diagnostics d;
  const double m = p.mass, n = s.sum[kSumFluid];
  d.mass = m * n;
  d.momentum = {m * s.sum[kSumMomentumX], m * s.sum[kSumMomentumY], m * s.sum[kSumMomentumZ]};
  d.kinetic = 0.5 * m * s.sum[kSumSpeed2];
  d.potential = m * s.sum[kSumHeight];
  d.densityMin = -s.top[kTopNegDensity];  // +inf without fluid, as the maxima are -inf
  d.densityMax = s.top[kTopDensity];
  d.maxPosition = {s.top[kTopX], s.top[kTopY], s.top[kTopZ]};
  d.escaped = (long long)s.sum[kSumEscaped];
  for (int w = 0; w < kEscapedWalls; ++w) d.escapedBy[std::size_t(w)] = (long long)s.sum[kSumEscapedWall + w];
  d.escapeDepth = std::max(0.0, s.top[kTopEscapeDepth]);
  d.excluded = (long long)s.sum[kSumExcluded];
  if (n > 0) {
    // The sums are of rho - rho0: the spread's two terms are of the spread's size, not of rho0^2
    // (summed about 1000 kg/m^3, an order of summation moved the spread by 2e-8 relative).
    const double shift = s.sum[kSumDensity] / n;
    d.densityMean = double(p.rho0) + shift;
    d.densityStd = std::sqrt(std::max(0.0, s.sum[kSumDensity2] / n - shift * shift));
  }
  return d;
}

Diagnostics computeDiagnostics(const HostState& s, const SphParams& p, const Scene* scene) {
  WallPlanes walls;
  const bool allSolids = wallPlanesOf(scene, walls);
  StateSums sums;
  for (std::size_t c = 0; c < s.size(); ++c) {
    addParticle(sums, s.posp[c], s.veld[c], s.id[c], p, walls);
    // Past kMaxWallSolids solids the planes hold the first ones: the others are tested here.
    if (allSolids || !isFluid(s.id[c], p) || walls.crossed(s.posp[c])) continue;
    const double v[3] = {s.posp[c].x, s.posp[c].y, s.posp[c].z};
    for (std::size_t b = std::size_t(kMaxWallSolids); b < scene->solids.size(); ++b)
      if (insideBlock(v, scene->solids[b].min, scene->solids[b].max)) {
        sums.sum[kSumEscaped] += 1.0;
        sums.sum[kSumEscapedWall + kEscapedSolid] += 1.0;
        break;
      }
  }
  return diagnosticsFromSums(sums, p);
}

}  // namespace ngrid
