#include "boundary_ghosts.hpp"

#include <cmath>

namespace ngrid {
namespace {

// A wall particle at x, outside the box on some axes: mirrored across each face it lies beyond.
Vec3d wallGhost(const Scene& sc, const Vec3d& x) {
  Vec3d g = x;
  for (int a = 0; a < 3; ++a) {
    if (x[a] < sc.boxMin[a]) g[a] = 2.0 * sc.boxMin[a] - x[a];
    else if (x[a] > sc.boxMax[a]) g[a] = 2.0 * sc.boxMax[a] - x[a];
  }
  return g;
}

// A solid's particle at x inside block b: mirrored across its nearest reachable faces.
Vec3d solidGhost(const Scene& sc, const SolidBlock& b, const Vec3d& x) {
  double best = INFINITY;
  double dist[6];
  for (int a = 0; a < 3; ++a) {
    // A face flush with the tank's wall (or beyond it) has no fluid on its other side.
    const bool lowOpen = b.min[a] > sc.boxMin[a], highOpen = b.max[a] < sc.boxMax[a];
    dist[2 * a] = lowOpen ? x[a] - b.min[a] : INFINITY;
    dist[2 * a + 1] = highOpen ? b.max[a] - x[a] : INFINITY;
    best = std::fmin(best, std::fmin(dist[2 * a], dist[2 * a + 1]));
  }
  Vec3d g = x;
  if (!std::isfinite(best)) return g;  // a block with no open face: its node is itself
  const double tie = 1e-3 * sc.spacing;  // lattice sites: distances differ by multiples of dp, or by rounding
  for (int a = 0; a < 3; ++a) {
    if (dist[2 * a] <= best + tie) g[a] = 2.0 * b.min[a] - x[a];
    else if (dist[2 * a + 1] <= best + tie) g[a] = 2.0 * b.max[a] - x[a];
  }
  return g;
}

bool inside(const SolidBlock& b, const Vec3d& x) {
  for (int a = 0; a < 3; ++a)
    if (x[a] < b.min[a] || x[a] > b.max[a]) return false;
  return true;
}

}  // namespace

std::vector<Vec4> boundaryGhosts(const Scene& scene, const HostState& s, std::uint32_t nFluid) {
  std::vector<Vec4> out(s.nReal - nFluid, Vec4{0, 0, 0, 0});
  for (std::size_t c = 0; c < s.size(); ++c) {
    const std::uint32_t id = s.id[c];
    if (!isActiveKind(id, s.nReal, ParticleKind::Boundary)) continue;
    const Vec4 p = s.posp[c];
    const Vec3d x{p.x, p.y, p.z};
    Vec3d g = wallGhost(scene, x);
    for (const SolidBlock& b : scene.solids)
      if (inside(b, x)) g = solidGhost(scene, b, x);
    out[idOf(id) - nFluid] = Vec4{float(g[0] - x[0]), float(g[1] - x[1]), float(g[2] - x[2]), 0.0f};
  }
  return out;
}

}  // namespace ngrid
