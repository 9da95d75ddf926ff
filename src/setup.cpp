#include "setup.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace ngrid {
namespace {

// A lattice count above this is refused outright, before any product can wrap; the particle code's
// id range (kIdLimit, kernels/particle_code.hpp) is checked on the counts afterwards.
constexpr std::size_t kLatticeLimit = (std::size_t(1) << 32) - (std::size_t(1) << 24);

// Lattice points along [lo, hi] at lo + (i + 1/2) spacing, as many as the length holds to the nearest
// (so that a block holds its volume of fluid within half a spacing: the last point stays inside);
// refused (before any loop) when the count would not be a sane integer.
long long latticeCount(double lo, double hi, double sp, const char* what) {
  const double n = std::floor((hi - lo) / sp + 0.5);
  if (!(n < 4.0e9)) {
    std::ostringstream os;
    os << "scene: " << what << " spans " << (hi - lo) / sp << " spacings on one axis (physics.spacing = " << sp
       << " m): far more particles than any machine holds";
    throw std::runtime_error(os.str());
  }
  return (long long)std::max(0.0, n);
}

std::array<long long, 3> latticeCounts(const Vec3d& lo, const Vec3d& hi, double sp, const char* what) {
  return {latticeCount(lo[0], hi[0], sp, what), latticeCount(lo[1], hi[1], sp, what),
          latticeCount(lo[2], hi[2], sp, what)};
}

// The count of a product of lattice counts, in double first so that it cannot wrap.
std::size_t product(const std::array<long long, 3>& n, const char* what) {
  const double v = double(n[0]) * double(n[1]) * double(n[2]);
  if (v > double(kLatticeLimit)) {
    std::ostringstream os;
    os << "scene: " << what << " holds about " << v << " particles, more than the id range (" << kIdLimit
       << "); raise physics.spacing";
    throw std::runtime_error(os.str());
  }
  return std::size_t(n[0]) * std::size_t(n[1]) * std::size_t(n[2]);
}

bool insideSolid(const Scene& s, double x, double y, double z) {
  // No fluid within half a spacing of a solid's face; a point at half a spacing (the lattice of
  // boundary.lattice = "box" beside a solid) stays, whichever way its coordinate rounded.
  const double m = 0.5 * s.spacing * (1.0 - 1e-9);
  for (const SolidBlock& b : s.solids)
    if (x > b.min[0] - m && x < b.max[0] + m && y > b.min[1] - m && y < b.max[1] + m && z > b.min[2] - m &&
        z < b.max[2] + m)
      return true;
  return false;
}

template <class F>
void forEachFluidPoint(const Scene& s, F&& f) {
  for (std::size_t bi = 0; bi < s.fluid.size(); ++bi) {
    const FluidBlock& b = s.fluid[bi];
    const auto n = latticeCounts(b.min, b.max, s.spacing, "a fluid block");
    for (long long k = 0; k < n[2]; ++k)
      for (long long j = 0; j < n[1]; ++j)
        for (long long i = 0; i < n[0]; ++i) {
          const double x = b.min[0] + (double(i) + 0.5) * s.spacing;
          const double y = b.min[1] + (double(j) + 0.5) * s.spacing;
          const double z = b.min[2] + (double(k) + 0.5) * s.spacing;
          if (!insideSolid(s, x, y, z)) f(bi, x, y, z);
        }
  }
}

bool hasFace(const Scene& s, const char* face) {
  for (const std::string& f : s.boundaryFaces)
    if (f == face) return true;
  return false;
}

// The box's walls: per axis the coordinates of the lower wall layers, the interior lattice and the
// upper wall layers (those of an absent face left out); a point of their product is a wall particle
// when any of its coordinates is a wall coordinate.
struct WallAxis {
  std::vector<double> coords;
  std::vector<char> wall;
};

std::array<WallAxis, 3> wallAxes(const Scene& s, int layers) {
  static const char* lower[3] = {"x-", "y-", "z-"};
  static const char* upper[3] = {"x+", "y+", "z+"};
  std::array<WallAxis, 3> ax;
  for (int a = 0; a < 3; ++a) {
    WallAxis& w = ax[a];
    if (hasFace(s, lower[a]))
      for (int l = layers - 1; l >= 0; --l) w.coords.push_back(s.boxMin[a] - (l + 0.5) * s.spacing), w.wall.push_back(1);
    const long long n = latticeCount(s.boxMin[a], s.boxMax[a], s.spacing, "the box");
    for (long long i = 0; i < n; ++i) w.coords.push_back(s.boxMin[a] + (double(i) + 0.5) * s.spacing), w.wall.push_back(0);
    if (hasFace(s, upper[a]))
      for (int l = 0; l < layers; ++l) w.coords.push_back(s.boxMax[a] + (l + 0.5) * s.spacing), w.wall.push_back(1);
  }
  return ax;
}

template <class F>
void forEachWallPoint(const Scene& s, int layers, F&& f) {
  if (s.boundaryFaces.empty()) return;
  const std::array<WallAxis, 3> ax = wallAxes(s, layers);
  for (std::size_t k = 0; k < ax[2].coords.size(); ++k)
    for (std::size_t j = 0; j < ax[1].coords.size(); ++j)
      for (std::size_t i = 0; i < ax[0].coords.size(); ++i)
        if (ax[0].wall[i] || ax[1].wall[j] || ax[2].wall[k]) f(ax[0].coords[i], ax[1].coords[j], ax[2].coords[k]);
}

// A solid's lattice, the `layers` nearest each of its faces (a hollow shell when it is thick).
template <class F>
void forEachSolidPoint(const Scene& s, int layers, F&& f) {
  for (const SolidBlock& b : s.solids) {
    const auto n = latticeCounts(b.min, b.max, s.spacing, "a solid block");
    auto shell = [&](long long i, int a) { return i < layers || i >= n[a] - layers; };
    for (long long k = 0; k < n[2]; ++k)
      for (long long j = 0; j < n[1]; ++j)
        for (long long i = 0; i < n[0]; ++i)
          if (shell(i, 0) || shell(j, 1) || shell(k, 2))
            f(b.min[0] + (double(i) + 0.5) * s.spacing, b.min[1] + (double(j) + 0.5) * s.spacing,
              b.min[2] + (double(k) + 0.5) * s.spacing);
  }
}

// Bounds on the count, in double, before any loop: exact for the walls and the solids' shells, and
// for the fluid without solids; a solid removes at most the fluid points of its widened box.
struct CountBounds {
  double lower = 0, upper = 0;
};

CountBounds countBounds(const Scene& s, const DerivedPhysics& d) {
  CountBounds c;
  for (const FluidBlock& b : s.fluid) {
    const auto n = latticeCounts(b.min, b.max, s.spacing, "a fluid block");
    const double all = double(product(n, "a fluid block"));
    double removed = 0;
    for (const SolidBlock& sb : s.solids) {
      double inside = 1;
      for (int a = 0; a < 3; ++a) {
        const double lo = std::max(b.min[a], sb.min[a] - 0.5 * s.spacing);
        const double hi = std::min(b.max[a], sb.max[a] + 0.5 * s.spacing);
        inside *= hi > lo ? std::min(double(n[a]), std::ceil((hi - lo) / s.spacing) + 1.0) : 0.0;
      }
      removed += inside;
    }
    c.upper += all;
    c.lower += std::max(0.0, all - removed);
  }
  if (d.wcsph) {
    double walls = 0;
    if (!s.boundaryFaces.empty()) {
      static const char* lower[3] = {"x-", "y-", "z-"};
      static const char* upper[3] = {"x+", "y+", "z+"};
      const auto n = latticeCounts(s.boxMin, s.boxMax, s.spacing, "the box");
      double all = 1, interior = 1;
      for (int a = 0; a < 3; ++a) {
        all *= double(n[a]) + (hasFace(s, lower[a]) ? d.boundaryLayers : 0) + (hasFace(s, upper[a]) ? d.boundaryLayers : 0);
        interior *= double(n[a]);
      }
      walls = all - interior;
    }
    for (const SolidBlock& b : s.solids) {
      const auto n = latticeCounts(b.min, b.max, s.spacing, "a solid block");
      double inner = 1;
      for (int a = 0; a < 3; ++a) inner *= std::max(0.0, double(n[a]) - 2.0 * d.boundaryLayers);
      walls += double(product(n, "a solid block")) - inner;
    }
    c.lower += walls;
    c.upper += walls;
  }
  return c;
}

// Refused at once, not after minutes of counting: more particles than ids, or surely more than fit.
void checkBounds(const Scene& s, const DerivedPhysics& d, std::size_t maxParticles) {
  const CountBounds c = countBounds(s, d);
  std::ostringstream os;
  if (c.lower > double(maxParticles))
    os << "scene: at least " << c.lower << " particles do not fit in memory; about " << maxParticles
       << " would fit (raise physics.spacing)";
  else if (c.upper > double(kIdLimit))
    os << "scene: about " << c.upper << " particles exceed the id range (" << kIdLimit << " ids, "
       << "kernels/particle_code.hpp) at physics.spacing = " << s.spacing << " m; raise physics.spacing";
  else
    return;
  throw std::runtime_error(os.str());
}

// Tait's inverse: the density whose pressure is p (Pa).
double taitDensity(double p, double rho0, double c0) {
  const double b = c0 * c0 * rho0 / 7.0;
  return rho0 * std::pow(std::max(0.0, 1.0 + p / b), 1.0 / 7.0);
}

}  // namespace

ParticleCounts countParticles(const Scene& s, const DerivedPhysics& d, std::size_t maxParticles) {
  checkBounds(s, d, maxParticles);
  ParticleCounts c;
  forEachFluidPoint(s, [&](std::size_t, double, double, double) { ++c.fluid; });
  if (d.wcsph) {
    forEachWallPoint(s, d.boundaryLayers, [&](double, double, double) { ++c.boundary; });
    forEachSolidPoint(s, d.boundaryLayers, [&](double, double, double) { ++c.boundary; });
  }
  if (c.fluid == 0) {
    if (!s.solids.empty())
      throw std::runtime_error("scene: the solid blocks leave no room for fluid: every lattice point of the fluid "
                               "blocks lies within half a spacing of a solid");
    throw std::runtime_error("scene: the fluid blocks hold no lattice point at physics.spacing = " +
                             std::to_string(s.spacing) + " m");
  }
  if (c.total() > maxParticles) {
    std::ostringstream os;
    os << "scene: " << c.total() << " particles do not fit in memory; about " << maxParticles
       << " would fit (raise physics.spacing)";
    throw std::runtime_error(os.str());
  }
  if (c.total() > kIdLimit)
    throw std::runtime_error("scene: " + std::to_string(c.total()) + " particles exceed the id range (" +
                             std::to_string(kIdLimit) + " ids, kernels/particle_code.hpp)");
  return c;
}

HostState fillScene(const Scene& s, const DerivedPhysics& d, std::size_t maxParticles) {
  const ParticleCounts n = countParticles(s, d, maxParticles);
  HostState st;
  st.nReal = std::uint32_t(n.total());
  st.nBound = std::uint32_t(n.boundary);
  st.withPrev = d.wcsph;
  st.posp.reserve(n.total());
  st.veld.reserve(n.total());
  st.id.reserve(n.total());
  const double rho0 = s.restDensity, g = -s.gravity[2];
  // Hydrostatic in WCSPH (a block's own top is its still-water level); at rest density in Mueller.
  auto add = [&](ParticleKind kind, double x, double y, double z, const Vec3d& v, double depth, double floorRho) {
    double rho = rho0, p = 0;
    if (d.wcsph && depth > 0 && g > 0) {
      p = rho0 * g * depth;
      rho = taitDensity(p, rho0, d.c0);
    }
    if (rho < floorRho) rho = floorRho, p = 0;
    st.posp.push_back({float(x), float(y), float(z), float(d.wcsph ? p : 0.0)});
    st.veld.push_back({float(v[0]), float(v[1]), float(v[2]), float(rho)});
    st.id.push_back(checkedCode(kind, st.id.size()));
  };
  forEachFluidPoint(s, [&](std::size_t b, double x, double y, double z) {
    add(ParticleKind::Fluid, x, y, z, s.fluid[b].velocity, s.fluid[b].max[2] - z, 0.0);
  });
  if (d.wcsph) {
    // A boundary particle takes the depth under the highest fluid block whose footprint, widened by
    // the support, covers it.
    auto wallDepth = [&](double x, double y, double z) {
      double depth = 0;
      for (const FluidBlock& b : s.fluid)
        if (x > b.min[0] - d.h && x < b.max[0] + d.h && y > b.min[1] - d.h && y < b.max[1] + d.h)
          depth = std::max(depth, b.max[2] - z);
      return depth;
    };
    const Vec3d still{0, 0, 0};
    auto boundary = [&](double x, double y, double z) {
      add(ParticleKind::Boundary, x, y, z, still, wallDepth(x, y, z), rho0);
    };
    forEachWallPoint(s, d.boundaryLayers, boundary);
    forEachSolidPoint(s, d.boundaryLayers, boundary);
    st.prev = st.veld;
  }
  return st;
}

SphParams makeSphParams(const Scene& s, const DerivedPhysics& d, std::uint32_t nReal, std::uint32_t nFluid) {
  SphParams p;
  p.nReal = nReal;
  p.nFluid = nFluid;
  p.mass = float(d.mass);
  p.rho0 = float(s.restDensity);
  for (int a = 0; a < 3; ++a) {
    p.gravity[a] = float(s.gravity[a]);
    p.lo[a] = float(s.boxMin[a]);
    p.hi[a] = float(s.boxMax[a]);
  }
  if (d.wcsph) {
    p.kernel = s.kernel;
    p.viscosityModel = s.viscosityModel;
    p.boundaryModel = s.boundaryModel;
    p.mdbcExtrapolation = s.mdbcExtrapolation;
    p.mdbcNoPenetration = s.mdbcNoPenetration ? 1 : 0;
    p.dp = float(s.spacing);
    p.diffusionTerm = s.densityDiffusion <= 0 ? kDiffusionNone : s.diffusionTerm;
    finishWcsphParams(p, d.kh, d.c0, s.alpha, s.kinematicViscosity, s.densityDiffusion);
    p.rhoOutMin = float(s.densityOutMin);
    p.rhoOutMax = float(s.densityOutMax);
    return p;
  }
  p.h = float(d.h);
  p.stiffness = float(d.stiffness);
  p.viscosity = float(d.viscosity);
  p.dt = float(d.dt);
  p.damping = float(s.wallDamping);
  // The wall layer is half a spacing wide; at full depth it pushes with c0^2 / h, a hundred times the
  // hydrostatic load of a deep column, and damps at about the layer's own frequency.
  p.wallRange = float(0.5 * s.spacing);
  p.wallStiffness = float(d.c0 * d.c0 / d.h);
  p.wallDamping = float(2.0 * std::sqrt(double(p.wallStiffness) / double(p.wallRange)));
  p.clampNegativePressure = s.clampNegativePressure ? 1 : 0;
  finishSphParams(p);
  return p;
}

std::size_t availableHostMemory() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  std::size_t kb = 0;
  std::string unit;
  while (in >> key >> kb >> unit)
    if (key == "MemAvailable:") return kb * 1024;
  return std::size_t(1) << 34;
}

}  // namespace ngrid
