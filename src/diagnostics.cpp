#include "diagnostics.hpp"

#include "kernels/excluded.hpp"
#include "kernels/particle_fields.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ngrid {

namespace {

// The walls a fluid particle may not cross: the scene's boundary faces as planes and its solid
// blocks, read once per call (not a string compare per particle and face).
struct Walls {
  bool lower[3] = {false, false, false}, upper[3] = {false, false, false};
  const Scene* scene = nullptr;  // none: nothing counts as crossed (the Mueller model, no scene)
  explicit Walls(const Scene* sc) : scene(sc && sc->model == kModelWcsph ? sc : nullptr) {
    if (!scene) return;
    static const char* lowerName[3] = {"x-", "y-", "z-"};
    static const char* upperName[3] = {"x+", "y+", "z+"};
    for (const std::string& f : scene->boundaryFaces)
      for (int a = 0; a < 3; ++a) {
        lower[a] = lower[a] || f == lowerName[a];
        upper[a] = upper[a] || f == upperName[a];
      }
  }
  // Whether a fluid particle at x has crossed one of them.
  bool crossed(const Vec4& x) const {
    if (!scene) return false;
    const double v[3] = {x.x, x.y, x.z};
    for (int a = 0; a < 3; ++a)
      if ((lower[a] && v[a] < scene->boxMin[a]) || (upper[a] && v[a] > scene->boxMax[a])) return true;
    for (const SolidBlock& b : scene->solids)
      if (v[0] > b.min[0] && v[0] < b.max[0] && v[1] > b.min[1] && v[1] < b.max[1] && v[2] > b.min[2] &&
          v[2] < b.max[2])
        return true;
    return false;
  }
};

}  // namespace

Diagnostics computeDiagnostics(const HostState& s, const SphParams& p, const Scene* scene) {
  Diagnostics d;
  d.densityMin = std::numeric_limits<double>::infinity();
  d.densityMax = -d.densityMin;
  d.maxPosition = {-d.densityMin, -d.densityMin, -d.densityMin};
  double sum = 0, sum2 = 0;
  long long n = 0;
  const double m = p.mass;
  const Walls walls(scene);
  for (std::size_t c = 0; c < s.size(); ++c) {
    if (isExcluded(s.id[c])) ++d.excluded;  // out of the sums: DualSPHysics leaves its excluded particles out too
    if (!isFluid(s.id[c], p)) continue;  // boundary particles, fillers and excluded particles
    const Vec4& x = s.posp[c];
    const Vec4& v = s.veld[c];
    d.mass += m;
    d.momentum[0] += m * v.x;
    d.momentum[1] += m * v.y;
    d.momentum[2] += m * v.z;
    d.kinetic += 0.5 * m * (double(v.x) * v.x + double(v.y) * v.y + double(v.z) * v.z);
    d.potential -= m * (double(p.gravity[0]) * (x.x - p.lo[0]) + double(p.gravity[1]) * (x.y - p.lo[1]) +
                        double(p.gravity[2]) * (x.z - p.lo[2]));
    const float rho = stateDensity(v);
    d.densityMin = std::min(d.densityMin, double(rho));
    d.densityMax = std::max(d.densityMax, double(rho));
    d.maxPosition = {std::max(d.maxPosition[0], double(x.x)), std::max(d.maxPosition[1], double(x.y)),
                     std::max(d.maxPosition[2], double(x.z))};
    if (walls.crossed(x)) ++d.escaped;
    sum += rho;
    sum2 += double(rho) * rho;
    ++n;
  }
  if (n > 0) {
    d.densityMean = sum / double(n);
    d.densityStd = std::sqrt(std::max(0.0, sum2 / double(n) - d.densityMean * d.densityMean));
  }
  return d;
}

}  // namespace ngrid
