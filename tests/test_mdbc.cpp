// mDBC's ghost-node interpolation (kernels/mdbc_math.hpp, English et al. 2022): first-order
// consistent, so a density field linear in space is extrapolated to a wall particle exactly, from a
// lattice of fluid cut off by the wall (where a plain Shepard sum is off by the missing half); the
// Shepard value where the system is singular, rho0 with no fluid near; DualSPHysics 5.4's pressure
// cloning, exact for hydrostatic water. And the ghost nodes of a
// tank's walls and of a solid block (src/boundary_ghosts.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "kernels/mdbc_math.hpp"
#include "src/boundary_ghosts.hpp"
#include "src/scene.hpp"

namespace ngrid {
namespace {

constexpr double kDp = 0.01, kRho0 = 1000.0;

SphParams params(int kernel) {
  SphParams p;
  p.rho0 = float(kRho0);
  p.mass = float(kRho0 * kDp * kDp * kDp);
  p.nReal = 1u << 30;
  p.nFluid = 1u << 29;
  p.kernel = kernel;
  p.boundaryModel = kBoundaryMdbc;
  p.mdbcExtrapolation = kMdbcGradient;
  p.gravity[2] = -9.81f;
  p.dp = float(kDp);
  finishWcsphParams(p, std::sqrt(3.0) * kDp, 20.0, 0.01, 1e-6, 0.1);
  return p;
}

// The mDBC density at a wall particle at height zb < 0 below a fluid lattice filling z > 0 (sites at
// (i + 1/2) dp), whose density is rho(x) = rhoRef (1 + gx x + gz z); its ghost node mirrored at -zb.
float wallDensity(const SphParams& p, double zb, double gx, double gz, int layers = 12, double rhoRef = kRho0) {
  const Vec4 b{0.003f, -0.002f, float(zb), 0.0f};
  const Vec4 off{0.0f, 0.0f, float(-2.0 * zb), 0.0f};
  const Vec4 g{b.x + off.x, b.y + off.y, b.z + off.z, 0.0f};
  MdbcSums s;
  for (int i = -8; i < 8; ++i)
    for (int j = -8; j < 8; ++j)
      for (int k = 0; k < layers; ++k) {
        const Vec4 x{float((i + 0.5) * kDp), float((j + 0.5) * kDp), float((k + 0.5) * kDp), 0.0f};
        s.add(g, x, float(rhoRef * (1.0 + gx * x.x + gz * x.z)), p);
      }
  return s.boundaryDensity(off, p);
}

TEST(Mdbc, ExtrapolatesALinearDensityToTheWallParticleExactly) {
  for (int kernel : {kKernelWendland, kKernelCubic})
    for (double zb : {-0.5 * kDp, -1.5 * kDp, -2.5 * kDp, -3.5 * kDp})
      for (double gz : {0.0, -2.0, 3.0}) {
        const SphParams p = params(kernel);
        const double gx = 0.5;
        const double want = kRho0 * (1.0 + gx * 0.003 + gz * zb);
        EXPECT_NEAR(wallDensity(p, zb, gx, gz), want, 2e-4 * kRho0) << "kernel " << kernel << " zb " << zb << " gz " << gz;
      }
}

// Pressure cloning (the default): a hydrostatic fluid (rho = rho0 + rho0 |g| (H - z) / c0^2, the
// linear equation of state's) gives the wall particle its own depth's value, on every layer.
TEST(Mdbc, PressureCloningGivesAHydrostaticWallItsDepthsDensity) {
  for (int kernel : {kKernelWendland, kKernelCubic}) {
    SphParams p = params(kernel);
    p.mdbcExtrapolation = kMdbcPressureClone;
    const double slope = 9.81 / (double(p.c0) * p.c0);  // (1/rho0) d rho / d depth
    const double H = 0.1;
    for (double zb : {-0.5 * kDp, -1.5 * kDp, -3.5 * kDp}) {
      // rho0 (1 + slope (H - z)) = rho0 (1 + slope H) + rho0 (-slope) z: the helper's linear field
      // about rho0 (1 + slope H).
      const double base = kRho0 * (1.0 + slope * H);
      const double got = wallDensity(p, zb, 0.0, -slope * kRho0 / base, 12, base);
      const double want = kRho0 * (1.0 + slope * (H - zb));
      EXPECT_NEAR(got, want, 0.01 * (want - kRho0)) << "kernel " << kernel << " zb " << zb;
    }
  }
}

// Shepard: the node's value as it is, which misses the linear part between the node and the particle.
TEST(Mdbc, ShepardTakesTheValueAtTheGhostNode) {
  SphParams p = params(kKernelWendland);
  p.mdbcExtrapolation = kMdbcShepard;
  const double zb = -1.5 * kDp, gz = 3.0;
  // The Shepard sum over a full support reproduces a linear field at the node itself, to the
  // lattice's consistency error.
  EXPECT_NEAR(wallDensity(p, zb, 0.0, gz), kRho0 * (1.0 - gz * zb), 2e-3 * kRho0);
  EXPECT_GT(std::fabs(wallDensity(p, zb, 0.0, gz) - kRho0 * (1.0 + gz * zb)), 0.05 * kRho0);
}

TEST(Mdbc, FallsBackToShepardWhereTheSystemIsSingularAndToRho0WithNoFluid) {
  const SphParams p = params(kKernelWendland);
  // One fluid particle: A is singular; the Shepard value is its own density.
  MdbcSums one;
  one.add({0, 0, 0, 0}, {0.004f, 0, 0, 0}, 1010.0f, p);
  EXPECT_NEAR(one.boundaryDensity({0, 0, 0.01f, 0}, p), 1010.0f, 1e-2f);
  const MdbcSums none;
  EXPECT_EQ(none.boundaryDensity({0, 0, 0.01f, 0}, p), p.rho0);
}

TEST(Mdbc, GhostNodesMirrorWallsEdgesAndTheOpenFacesOfASolid) {
  const Scene sc = parseScene(
      "name = \"g\"\n[box]\nmin = [0.0, 0.0, 0.0]\nmax = [1.0, 0.5, 0.6]\n[[fluid]]\nmin = [0.0, 0.0, 0.0]\n"
      "max = [0.2, 0.5, 0.3]\n[[solid]]\nmin = [0.5, 0.0, 0.0]\nmax = [0.6, 0.5, 0.2]\n[physics]\nspacing = 0.02\n",
      "<ghosts>", {});
  HostState s;
  s.resize(4);
  s.nReal = 4;
  s.nBound = 4;
  const Vec4 at[4] = {{0.3f, 0.2f, -0.03f, 0}, {-0.01f, 0.2f, -0.03f, 0}, {0.51f, 0.2f, 0.1f, 0}, {0.59f, 0.2f, 0.19f, 0}};
  for (std::uint32_t i = 0; i < 4; ++i) {
    s.posp[i] = at[i];
    s.id[i] = makeCode(ParticleKind::Boundary, i);
  }
  const std::vector<Vec4> g = boundaryGhosts(sc, s, 0);
  ASSERT_EQ(g.size(), 4u);
  // Under the floor: straight up, across z = 0.
  EXPECT_NEAR(g[0].z, 0.06f, 1e-6f);
  EXPECT_EQ(g[0].x, 0.0f);
  // Under the floor and beyond x-: diagonally in, across both.
  EXPECT_NEAR(g[1].x, 0.02f, 1e-6f);
  EXPECT_NEAR(g[1].z, 0.06f, 1e-6f);
  // In the solid, nearest its x- face (its bottom is on the floor, its y faces on the tank's walls).
  EXPECT_NEAR(g[2].x, -0.02f, 1e-6f);
  EXPECT_EQ(g[2].z, 0.0f);
  // In the solid's top edge at x+: across both the x+ and the top face, as near as each other.
  EXPECT_NEAR(g[3].x, 0.02f, 1e-5f);
  EXPECT_NEAR(g[3].z, 0.02f, 1e-5f);
}

// DualSPHysics 5.4's penetration control (kernels/mdbc_math.hpp NoPenetrationSums): a fluid particle
// moving towards a first-layer wall particle within reach has its velocity towards the wall reflected
// (f = 2 at a spacing of a centimetre); moving away, beside a deeper layer, or too far, it is left alone.
TEST(Mdbc, NoPenetrationReflectsOnlyTheVelocityTowardsAFirstLayerWallWithinReach) {
  const SphParams p = params(kKernelWendland);
  const Vec4 wall{0.0f, 0.0f, float(-0.5 * kDp), 0.0f};
  const Vec4 first{0.0f, 0.0f, float(kDp), 0.0f}, third{0.0f, 0.0f, float(5 * kDp), 0.0f};  // offsets to the ghost
  const Vec4 near{0.002f, 0.0f, float(0.2 * kDp), 0.0f};  // 0.7 dp above the wall particle (under 0.75)
  auto shiftOf = [&](const Vec4& pa, const Vec4& va, const Vec4& off) {
    NoPenetrationSums s;
    s.add(pa, va, wall, off, p);
    return s.result();
  };
  const Vec4 down = shiftOf(near, Vec4{0.3f, 0.1f, -0.5f, 1000.0f}, first);
  EXPECT_EQ(down.w, 1.0f);
  EXPECT_FLOAT_EQ(down.z, 1.0f) << "-f v n^2 with f = 2: the approach at 0.5 m/s reflected";
  EXPECT_EQ(down.x, 0.0f) << "no normal component along x";
  EXPECT_EQ(shiftOf(near, Vec4{0.0f, 0.0f, 0.5f, 1000.0f}, first).w, 0.0f) << "moving away";
  EXPECT_EQ(shiftOf(near, Vec4{0.0f, 0.0f, -0.5f, 1000.0f}, third).w, 0.0f) << "a third-layer particle";
  const Vec4 above{0.0f, 0.0f, float(0.3 * kDp), 0.0f};  // 0.8 dp above it: not yet within 0.75 of the normal
  EXPECT_EQ(shiftOf(above, Vec4{0.0f, 0.0f, -0.5f, 1000.0f}, first).w, 0.0f) << "0.8 dp along the normal";
  const Vec4 far{float(1.1 * kDp), 0.0f, float(0.1 * kDp), 0.0f};  // 0.6 dp along the normal, 1.25 dp away
  EXPECT_EQ(shiftOf(far, Vec4{0.0f, 0.0f, -0.5f, 1000.0f}, first).w, 0.0f) << "beyond 1.25 dp";
  // Two wall particles, one counted: the mean over the counted.
  NoPenetrationSums two;
  two.add(near, Vec4{0.0f, 0.0f, -0.5f, 1000.0f}, wall, first, p);
  two.add(near, Vec4{0.0f, 0.0f, -0.5f, 1000.0f}, Vec4{0.0f, 0.0f, float(-2.5 * kDp), 0.0f}, first, p);
  EXPECT_FLOAT_EQ(two.result().z, 1.0f);
  // Applied: the new velocity is v^n plus the shift, the displacement that velocity times dt.
  Vec4 pos{1, 2, 3, 7}, vel{9, 9, 9, 1000};
  applyNoPenetration(pos, vel, Vec4{0, 0, 0.5f, 7}, Vec4{0.3f, 0.1f, -0.5f, 1000}, down, 0.01f);
  EXPECT_FLOAT_EQ(vel.z, 0.5f);
  EXPECT_FLOAT_EQ(pos.z, 0.505f);
  EXPECT_EQ(vel.x, 9.0f) << "an axis without a shift keeps the integrator's value";
  EXPECT_EQ(pos.w, 7.0f);
}

}  // namespace
}  // namespace ngrid
