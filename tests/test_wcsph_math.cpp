// The weakly compressible SPH pair terms (kernels/wcsph_math.hpp) against analytic results on a
// regular lattice: the kernels' normalisation, the pressure gradient of a linear pressure field, the
// divergence of linear velocity fields, the viscous and diffusive terms of uniform and hydrostatic
// fields, and the equation of state.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "kernels/sph_math.hpp"
#include "kernels/wcsph_math.hpp"

namespace ngrid {
namespace {

constexpr double kDp = 0.01;      // m
constexpr double kRho0 = 1000.0;  // kg/m^3
constexpr double kG = 9.81;

// A boundary particle's code (kernels/particle_code.hpp).
const std::uint32_t kWall = makeCode(ParticleKind::Boundary, 1u << 28);

SphParams lattice(int kernel, double coefh = 1.0, int viscosity = kViscosityArtificial) {
  SphParams p;
  p.rho0 = float(kRho0);
  p.mass = float(kRho0 * kDp * kDp * kDp);
  p.gravity[2] = float(-kG);
  p.nReal = 1u << 30;
  p.nFluid = 1u << 28;  // the boundary particles' ids follow
  p.kernel = kernel;
  p.viscosityModel = viscosity;
  p.diffusionTerm = kDiffusionFourtakas;
  const double c0 = 20.0 * std::sqrt(kG * 0.3);
  finishWcsphParams(p, coefh * std::sqrt(3.0) * kDp, c0, 0.01, 1e-6, 0.1);
  return p;
}

// The lattice points around the origin within the support (the origin first).
std::vector<Vec4> neighbourhood(const SphParams& p) {
  std::vector<Vec4> out{{0, 0, 0, 0}};
  const int n = int(std::ceil(p.h / kDp)) + 1;
  for (int k = -n; k <= n; ++k)
    for (int j = -n; j <= n; ++j)
      for (int i = -n; i <= n; ++i)
        if (i || j || k) out.push_back({float(i * kDp), float(j * kDp), float(k * kDp), 0});
  return out;
}

// The interaction of the particle at the origin with every other lattice point, with pressure,
// velocity and density fields given as functions of position.
template <class P, class V, class R>
WcsphAccumulator interactAtOrigin(const SphParams& p, P pressure, V velocity, R density, std::uint32_t otherId = 1,
                                  bool freeSurface = false) {
  std::vector<Vec4> pts = neighbourhood(p);
  // At a free surface: the neighbours below only.
  if (freeSurface) pts.erase(std::remove_if(pts.begin() + 1, pts.end(), [](const Vec4& x) { return x.z > 0; }), pts.end());
  auto state = [&](const Vec4& x, Vec4& pos, Vec4& vel) {
    pos = {x.x, x.y, x.z, float(pressure(x))};
    const auto v = velocity(x);
    vel = {float(v[0]), float(v[1]), float(v[2]), float(density(x))};
  };
  Vec4 pa, va;
  state(pts[0], pa, va);
  WcsphAccumulator acc;
  for (std::size_t b = 1; b < pts.size(); ++b) {
    Vec4 pb, vb;
    state(pts[b], pb, vb);
    acc.addFluid(pa, va, pb, vb, otherId, p);
  }
  return acc;
}

const auto kAtRest = [](const Vec4&) { return std::array<double, 3>{0, 0, 0}; };
const auto kRestDensity = [](const Vec4&) { return kRho0; };

class BothKernels : public ::testing::TestWithParam<int> {};

TEST_P(BothKernels, IntegrateToOneOverTheLatticeAndTheContinuum) {
  const SphParams p = lattice(GetParam());
  // The continuum: 4 pi int_0^2h W(r) r^2 dr = 1 (midpoint rule).
  double integral = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double r = (i + 0.5) * p.h / n;
    integral += 4.0 * M_PI * r * r * kernelValue(float(r * r), p) * (p.h / n);
  }
  EXPECT_NEAR(integral, 1.0, 1e-4);
  // The lattice: sum_b V_b W_ab (self included) = 1 within 1%.
  double sum = 0;
  for (const Vec4& x : neighbourhood(p)) {
    const float r2 = x.x * x.x + x.y * x.y + x.z * x.z;
    if (r2 < p.h2) sum += kDp * kDp * kDp * kernelValue(r2, p);
  }
  EXPECT_NEAR(sum, 1.0, 0.01);
}

TEST_P(BothKernels, TheGradientIsTheDerivativeOfTheKernel) {
  const SphParams p = lattice(GetParam());
  for (double q : {0.3, 0.8, 1.2, 1.7}) {
    const double r = q * p.kh, e = 1e-4 * p.kh;
    const double dWdr = (kernelValue(float((r + e) * (r + e)), p) - kernelValue(float((r - e) * (r - e)), p)) / (2 * e);
    EXPECT_NEAR(kernelGradFactor(float(r * r), p) * r, dWdr, 2e-3 * std::fabs(dWdr)) << "q = " << q;
  }
}

TEST_P(BothKernels, ALinearPressureFieldGivesMinusItsGradientOverRho) {
  const SphParams p = lattice(GetParam());
  const double G[3] = {1500.0, -700.0, 9810.0};  // Pa/m
  const auto pressure = [&](const Vec4& x) { return 20000.0 + G[0] * x.x + G[1] * x.y + G[2] * x.z; };
  const WcsphAccumulator acc = interactAtOrigin(p, pressure, kAtRest, kRestDensity);
  const double a[3] = {acc.ax, acc.ay, acc.az};
  // The cubic's tensile correction adds a term of its own, small against the gradient.
  for (int d = 0; d < 3; ++d) EXPECT_NEAR(a[d], -G[d] / kRho0, 0.02 * 9.81) << "axis " << d;
  for (int d = 0; d < 3; ++d) EXPECT_NEAR(a[d] / (-G[d] / kRho0), 1.0, 0.02) << "axis " << d;
}

TEST_P(BothKernels, AUniformVelocityHasNoDivergenceAndNoViscousForce) {
  const SphParams p = lattice(GetParam());
  const auto uniform = [](const Vec4&) { return std::array<double, 3>{1.3, -0.4, 2.2}; };
  for (int visc : {kViscosityArtificial, kViscosityLaminar}) {
    SphParams q = p;
    q.viscosityModel = visc;
    const WcsphAccumulator acc = interactAtOrigin(q, [](const Vec4&) { return 0.0; }, uniform, kRestDensity);
    EXPECT_EQ(acc.ar, 0.0f);
    EXPECT_EQ(acc.ax, 0.0f);
    EXPECT_EQ(acc.ay, 0.0f);
    EXPECT_EQ(acc.az, 0.0f);
    EXPECT_EQ(acc.visc, 0.0f);
  }
}

TEST_P(BothKernels, TheContinuityEquationGivesMinusRhoTimesTheDivergence) {
  const SphParams p = lattice(GetParam());
  // v = (s x, 0, 0) and v = (0, s y, s z): drho/dt = -rho0 div v.
  const double s = 0.7;  // 1/s
  const auto shearless = [&](const Vec4& x) { return std::array<double, 3>{s * x.x, 0, 0}; };
  const auto planar = [&](const Vec4& x) { return std::array<double, 3>{0, s * x.y, s * x.z}; };
  const auto zero = [](const Vec4&) { return 0.0; };
  EXPECT_NEAR(interactAtOrigin(p, zero, shearless, kRestDensity).ar / (-kRho0 * s), 1.0, 0.02);
  EXPECT_NEAR(interactAtOrigin(p, zero, planar, kRestDensity).ar / (-kRho0 * 2 * s), 1.0, 0.02);
}

TEST_P(BothKernels, ArtificialViscosityActsOnApproachOnly) {
  const SphParams p = lattice(GetParam());
  const auto zero = [](const Vec4&) { return 0.0; };
  // Converging in x (v = -s x): a viscous pressure resists it; the force on the centre is zero by
  // symmetry, but the dt term sees the approach.
  const auto converging = [](const Vec4& x) { return std::array<double, 3>{-0.5 * x.x, 0, 0}; };
  const auto diverging = [](const Vec4& x) { return std::array<double, 3>{0.5 * x.x, 0, 0}; };
  const WcsphAccumulator c = interactAtOrigin(p, zero, converging, kRestDensity);
  const WcsphAccumulator d = interactAtOrigin(p, zero, diverging, kRestDensity);
  EXPECT_NEAR(c.ax, 0.0f, 1e-6);
  EXPECT_EQ(c.visc, 0.0f);  // every pair approaches: v_ab . r_ab < 0, the max stays at 0
  EXPECT_GT(d.visc, 0.0f);
  // A particle moving alone through fluid at rest is braked.
  const auto one = [](const Vec4& x) {
    return x.x == 0 && x.y == 0 && x.z == 0 ? std::array<double, 3>{1.0, 0, 0} : std::array<double, 3>{0, 0, 0};
  };
  EXPECT_LT(interactAtOrigin(p, zero, one, kRestDensity).ax, 0.0f);
  SphParams lam = p;
  lam.viscosityModel = kViscosityLaminar;
  EXPECT_LT(interactAtOrigin(lam, zero, one, kRestDensity).ax, 0.0f);
}

TEST_P(BothKernels, DensityDiffusionVanishesInAHydrostaticColumnAndSmoothsABump) {
  const SphParams p = lattice(GetParam());
  const double H = 0.3, c0 = p.c0;
  const double B = c0 * c0 * kRho0 / 7.0;
  // Hydrostatic density: the inverse of Tait for p = rho0 g (H - z).
  const auto hydro = [&](const Vec4& x) { return kRho0 * std::pow(1.0 + kRho0 * kG * (H - 0.15 - x.z) / B, 1.0 / 7.0); };
  const auto zero = [](const Vec4&) { return 0.0; };
  const WcsphAccumulator still = interactAtOrigin(p, zero, kAtRest, hydro);
  // One particle 1% denser than its neighbours: the term pulls it back.
  const auto bump = [&](const Vec4& x) { return x.x == 0 && x.y == 0 && x.z == 0 ? 1.01 * kRho0 : kRho0; };
  const WcsphAccumulator b = interactAtOrigin(p, zero, kAtRest, bump);
  EXPECT_LT(b.diffusion, 0.0f);
  EXPECT_LT(std::fabs(still.diffusion), 1e-4 * std::fabs(b.diffusion));
  // At the free surface (neighbours below only) the column's density gradient no longer cancels by
  // symmetry: without the hydrostatic part the term would diffuse it; with it, it stays still.
  SphParams noH = p;
  noH.diffusionGz = 0;
  const float surface = interactAtOrigin(p, zero, kAtRest, hydro, 1, true).diffusion;
  const float surfaceNoH = interactAtOrigin(noH, zero, kAtRest, hydro, 1, true).diffusion;
  EXPECT_GT(std::fabs(surfaceNoH), 100 * std::fabs(surface));
  EXPECT_LT(std::fabs(surface), 1e-3 * std::fabs(b.diffusion));
  // Near walls (DualSPHysics' DensityDT=2) a boundary neighbour turns the particle's term off.
  const WcsphAccumulator nearWall = interactAtOrigin(p, zero, kAtRest, bump, kWall);
  EXPECT_TRUE(nearWall.diffusionOff);
  EXPECT_EQ(nearWall.densityRate(), nearWall.ar);
  SphParams full = p;
  full.diffusionTerm = kDiffusionFourtakasFull;
  EXPECT_FALSE(interactAtOrigin(full, zero, kAtRest, bump, kWall).diffusionOff);
}

INSTANTIATE_TEST_SUITE_P(Wcsph, BothKernels, ::testing::Values(int(kKernelWendland), int(kKernelCubic)),
                         [](const auto& info) { return info.param == kKernelWendland ? "Wendland" : "Cubic"; });

TEST(Wcsph, TaitIsZeroAtRestAndItsInverseIsHydrostatic) {
  const SphParams p = lattice(kKernelWendland);
  EXPECT_EQ(taitPressure(float(kRho0), p), 0.0f);
  const double B = double(p.c0) * p.c0 * kRho0 / 7.0;
  for (double depth : {0.01, 0.1, 0.3}) {
    const double pr = kRho0 * kG * depth;
    const double rho = kRho0 * std::pow(1.0 + pr / B, 1.0 / 7.0);
    EXPECT_NEAR(taitPressure(float(rho), p), pr, 1e-3 * pr + 0.05) << "depth " << depth;
  }
  EXPECT_LT(taitPressure(float(0.99 * kRho0), p), 0.0f);  // tension is allowed, not clamped
  for (double t : {-1e-2, -1e-4, 3e-5, 1e-2})
    EXPECT_NEAR(hydrostaticDensityDifference(float(t), p), kRho0 * (std::pow(1.0 + t, 1.0 / 7.0) - 1.0),
                1e-6 * kRho0 * std::fabs(t));
}

TEST(Wcsph, BoundaryParticlesSeeOnlyFluidAndKeepTheirPlace) {
  const SphParams p = lattice(kKernelWendland);
  const Vec4 pa{0, 0, 0, 0}, va{0, 0, 0, float(kRho0)};
  WcsphAccumulator acc;
  // A fluid neighbour approaching compresses the boundary particle; a boundary one adds nothing.
  acc.addBoundary(pa, va, Vec4{float(kDp), 0, 0, 0}, Vec4{-1.0f, 0, 0, float(kRho0)}, 0, p);
  const float ar = acc.ar;
  EXPECT_GT(ar, 0.0f);
  acc.addBoundary(pa, va, Vec4{0, float(kDp), 0, 0}, Vec4{0, -1.0f, 0, float(kRho0)}, kWall, p);
  EXPECT_EQ(acc.ar, ar);
  // Its step: the density evolves, never under rho0, and it does not move.
  Vec4 pos{0.1f, 0.2f, 0.3f, 0}, vel{0, 0, 0, float(kRho0)}, prev = vel;
  const VerletStep s{1e-4f, 0.5e-8f, 2e-4f, 0};
  verletParticle(pos, vel, prev, Vec4{5.0f, 5.0f, 5.0f, -100.0f}, kWall, s, p);
  EXPECT_EQ(pos.x, 0.1f);
  EXPECT_EQ(pos.z, 0.3f);
  EXPECT_EQ(vel.x, 0.0f);
  EXPECT_EQ(vel.w, float(kRho0));
  verletParticle(pos, vel, prev, Vec4{0, 0, 0, 1000.0f}, kWall, s, p);
  EXPECT_NEAR(vel.w, kRho0 + 2e-4 * 1000.0, 1e-3);
  EXPECT_GT(pos.w, 0.0f);
}

TEST(Wcsph, VerletIsLeapfrogAndEveryFortiethStepIsEuler) {
  const SphParams p = lattice(kKernelWendland);
  // Free fall from rest under gravity alone: Verlet reproduces z = -g t^2 / 2 exactly (in exact
  // arithmetic) for a constant acceleration once started by an Euler step.
  const double dt = 1e-3;
  Vec4 pos{0, 0, 1, 0}, vel{0, 0, 0, float(kRho0)}, prev = vel;
  const Vec4 none{0, 0, 0, 0};
  const VerletStep euler{float(dt), float(0.5 * dt * dt), float(dt), 1};
  const VerletStep verlet{float(dt), float(0.5 * dt * dt), float(2 * dt), 0};
  verletParticle(pos, vel, prev, none, 0, euler, p);
  for (int i = 1; i < 100; ++i) verletParticle(pos, vel, prev, none, 0, verlet, p);
  const double t = 100 * dt;
  EXPECT_NEAR(vel.z, -kG * t, 1e-4);
  EXPECT_NEAR(pos.z, 1.0 - 0.5 * kG * t * t, 1e-5);
  EXPECT_EQ(prev.w, float(kRho0));
}

TEST(Mueller, ThePaperPressureForceIsAboutHalfTheGradient) {
  // The defect that the WCSPH model fixes, measured the same way (issue: "the pair term gives 0.47
  // of -grad p / rho"): Mueller's spiky pair force on a lattice with a linear pressure field.
  SphParams p;
  p.h = float(2 * kDp);
  p.rho0 = float(kRho0);
  p.mass = float(kRho0 * kDp * kDp * kDp);
  p.viscosity = 0;
  p.nReal = 1u << 30;
  finishSphParams(p);
  const double G = 9810.0;
  ForceAccumulator acc;
  const Vec4 pa{0, 0, 0, 20000.0f}, va{0, 0, 0, float(kRho0)};
  for (int k = -3; k <= 3; ++k)
    for (int j = -3; j <= 3; ++j)
      for (int i = -3; i <= 3; ++i) {
        if (!i && !j && !k) continue;
        const Vec4 pb{float(i * kDp), float(j * kDp), float(k * kDp), float(20000.0 + G * k * kDp)};
        acc.add(pa, va, pb, Vec4{0, 0, 0, float(kRho0)}, p);
      }
  const double ratio = acc.az / (-G / kRho0);
  EXPECT_GT(ratio, 0.3);
  EXPECT_LT(ratio, 0.7);
}

}  // namespace
}  // namespace ngrid
