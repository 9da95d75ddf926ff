// The run's diagnostics (src/diagnostics.hpp): which fluid particles count as past a wall.
#include <gtest/gtest.h>

#include "kernels/particle_code.hpp"
#include <algorithm>
#include <cmath>

#include "src/diagnostics.hpp"
#include "src/simulation.hpp"
#include "test_solid_tank.hpp"
#include "src/scene.hpp"

using namespace ngrid;

namespace {

struct Placed {
  Vec4 at;
  ParticleKind kind;
};

// A state of the given particles, ids in order, each at rest with density 1000.
HostState stateOf(const std::vector<Placed>& ps, SphParams& p) {
  HostState s;
  s.resize(ps.size());
  for (std::size_t i = 0; i < ps.size(); ++i) {
    s.posp[i] = ps[i].at;
    s.veld[i] = {0, 0, 0, 1000};
    s.id[i] = makeCode(ps[i].kind, std::uint32_t(i));
    if (ps[i].kind == ParticleKind::Boundary) ++s.nBound;
  }
  s.nReal = std::uint32_t(ps.size());
  p.nReal = s.nReal;
  p.nFluid = s.nFluid();
  p.mass = 1;
  return s;
}

Scene boxWithSolid() {
  Scene sc;
  sc.model = kModelWcsph;
  sc.boxMin = {0, 0, 0};
  sc.boxMax = {1, 1, 1};
  sc.boundaryFaces = {"x-", "x+", "y-", "y+", "z-"};  // no lid
  sc.solids = {SolidBlock{{0.4, 0.4, 0.0}, {0.6, 0.6, 0.5}}};
  return sc;
}

}  // namespace

TEST(Diagnostics, AFluidParticlePastAWallFaceOrInsideASolidIsCountedOthersAreNot) {
  SphParams p;
  const HostState s = stateOf({{{0.2f, 0.2f, 0.2f, 0}, ParticleKind::Fluid},      // inside: no
                               {{-0.01f, 0.5f, 0.2f, 0}, ParticleKind::Fluid},    // past x-: yes
                               {{0.2f, 1.02f, 0.2f, 0}, ParticleKind::Fluid},     // past y+: yes
                               {{0.2f, 0.2f, 1.3f, 0}, ParticleKind::Fluid},      // above the box, no lid: no
                               {{0.5f, 0.5f, 0.25f, 0}, ParticleKind::Fluid},     // inside the solid: yes
                               {{0.5f, 0.5f, 0.55f, 0}, ParticleKind::Fluid},     // above the solid: no
                               {{-0.02f, 0.5f, 0.2f, 0}, ParticleKind::Boundary}},  // a wall particle: never
                              p);
  const Scene sc = boxWithSolid();
  EXPECT_EQ(computeDiagnostics(s, p, &sc).escaped, 3);
  Scene lid = sc;
  lid.boundaryFaces.push_back("z+");
  EXPECT_EQ(computeDiagnostics(s, p, &lid).escaped, 4);
  Scene open = sc;
  open.boundaryFaces = {"z-"};
  open.solids.clear();
  EXPECT_EQ(computeDiagnostics(s, p, &open).escaped, 0);
  EXPECT_EQ(computeDiagnostics(s, p).escaped, 0) << "without a scene nothing is counted";
  Scene mueller = sc;
  mueller.model = kModelMueller;
  EXPECT_EQ(computeDiagnostics(s, p, &mueller).escaped, 0) << "the Mueller model has no walls to cross";
  EXPECT_DOUBLE_EQ(computeDiagnostics(s, p, &sc).mass, 6.0) << "six fluid particles of unit mass";
}

// Each escaped particle is counted once, against the wall it lies furthest past, with the deepest depth.
TEST(Diagnostics, EscapesAreCountedByTheWallCrossedWithTheDeepestDepth) {
  SphParams p;
  const HostState s = stateOf({{{-0.01f, 0.5f, 0.2f, 0}, ParticleKind::Fluid},    // x-, 0.01 deep
                               {{1.003f, 0.5f, 0.2f, 0}, ParticleKind::Fluid},    // x+, 0.003
                               {{1.002f, 1.03f, 0.2f, 0}, ParticleKind::Fluid},   // a corner: y+, 0.03, not x+
                               {{0.5f, 0.5f, -0.004f, 0}, ParticleKind::Fluid},   // z-
                               {{0.45f, 0.5f, 0.25f, 0}, ParticleKind::Fluid},    // the solid, 0.05 from x = 0.4
                               {{0.2f, 0.2f, 0.2f, 0}, ParticleKind::Fluid},      // none
                               {{-0.5f, 0.5f, 0.2f, 0}, ParticleKind::Boundary}},   // a wall particle: never
                              p);
  const Scene sc = boxWithSolid();
  const Diagnostics d = computeDiagnostics(s, p, &sc);
  EXPECT_EQ(d.escaped, 5);
  const std::array<long long, kEscapedWalls> want{1, 1, 0, 1, 1, 0, 1};
  EXPECT_EQ(d.escapedBy, want);
  EXPECT_NEAR(d.escapeDepth, 0.05, 1e-6) << "the particle inside the solid lies deepest";
  const HostState shallow = stateOf({{{1.003f, 0.5f, 0.2f, 0}, ParticleKind::Fluid}}, p);
  EXPECT_NEAR(computeDiagnostics(shallow, p, &sc).escapeDepth, 0.003, 1e-6);
  const HostState none = stateOf({{{0.2f, 0.2f, 0.2f, 0}, ParticleKind::Fluid}}, p);
  EXPECT_EQ(computeDiagnostics(none, p, &sc).escapeDepth, 0.0);
}

TEST(Diagnostics, SolidsBeyondThoseThePlanesHoldAreStillCounted) {
  SphParams p;
  const HostState s = stateOf({{{0.5f, 0.5f, 0.25f, 0}, ParticleKind::Fluid},   // in the last solid: yes
                               {{0.2f, 0.2f, 0.2f, 0}, ParticleKind::Fluid}},   // in none: no
                              p);
  Scene sc = boxWithSolid();
  const SolidBlock target = sc.solids[0];
  sc.solids.assign(std::size_t(kMaxWallSolids) + 3, SolidBlock{{0.9, 0.9, 0.9}, {0.95, 0.95, 0.95}});
  sc.solids.back() = target;
  WallPlanes w;
  EXPECT_FALSE(wallPlanesOf(&sc, w)) << "more solids than the planes hold";
  EXPECT_EQ(w.solids, kMaxWallSolids);
  EXPECT_EQ(computeDiagnostics(s, p, &sc).escaped, 1);
}

// An output's diagnostics summed where the state lives (Simulation::diagnostics, each backend's
// stateSums) against those of the fetched state: on one rank the same particles in the same order,
// so the same bits; a dam break with a solid, after fluid has moved, with both searches.
TEST(Diagnostics, SummedWhereTheStateLivesEqualsTheFetchedStates) {
  for (const char* neighbors : {"grid", "uniform"}) {
    const Scene sc = test::solidTank(neighbors, 0.02);
    SimulationOptions o;
    o.backend = "cpu";
    Simulation sim(sc, o);
    for (int i = 0; i < 40; ++i) sim.advance();
    const Diagnostics a = sim.diagnostics(), b = computeDiagnostics(sim.fetch(), sim.params(), &sc);
    EXPECT_GT(a.kinetic, 0.0) << neighbors << ": the fluid moves";
    EXPECT_GT(a.mass, 0.0);
    test::expectSameDiagnostics(a, b, 0.0, neighbors);
    EXPECT_LT(a.densityMin, a.densityMax) << neighbors;
  }
}

// A particle whose density is not a number (a state gone bad between the finiteness checks) leaves
// the least and largest densities to the others, whatever its place, as std::min and std::max did.
TEST(Diagnostics, ANotANumberDensityNeverBecomesTheLeastOrLargest) {
  for (std::size_t bad = 0; bad < 4; ++bad) {
    SphParams p;
    HostState s = stateOf({{{0.1f, 0.1f, 0.1f, 0}, ParticleKind::Fluid},
                           {{0.2f, 0.1f, 0.1f, 0}, ParticleKind::Fluid},
                           {{0.3f, 0.1f, 0.1f, 0}, ParticleKind::Fluid},
                           {{0.4f, 0.1f, 0.1f, 0}, ParticleKind::Fluid}},
                          p);
    const float rho[4] = {1000.0f, 990.0f, 1010.0f, 1005.0f};
    for (std::size_t i = 0; i < 4; ++i) s.veld[i].w = rho[i];
    s.veld[bad].w = std::nanf("");
    float lo = 2000.0f, hi = 0.0f;
    for (std::size_t i = 0; i < 4; ++i)
      if (i != bad) lo = std::min(lo, rho[i]), hi = std::max(hi, rho[i]);
    const Diagnostics d = computeDiagnostics(s, p);
    EXPECT_EQ(d.densityMin, double(lo)) << "NaN at " << bad;
    EXPECT_EQ(d.densityMax, double(hi)) << "NaN at " << bad;
  }
}

// The density spread is summed about the rest density: summed about zero, rho^2 ~ 1e6 against a
// spread^2 ~ 0.1 lost eight digits, and the card's block order moved the spread by 2e-8 relative
// (H200, 2026-12-24). The spread of 20,000 densities near 1000 kg/m^3 equals the two-pass value and
// does not depend on the order the cells are summed in.
TEST(Diagnostics, TheDensitySpreadDoesNotCancelAgainstTheRestDensity) {
  SphParams p;
  std::vector<Placed> ps;
  const std::size_t n = 20000;
  for (std::size_t i = 0; i < n; ++i) ps.push_back({{0.5f, 0.5f, 0.5f, 0}, ParticleKind::Fluid});
  HostState s = stateOf(ps, p), reversed = s;
  p.rho0 = 1000.0f;
  for (std::size_t i = 0; i < n; ++i) s.veld[i].w = 1000.3f + 0.5f * float(std::sin(0.37 * double(i)));
  for (std::size_t i = 0; i < n; ++i) reversed.veld[i].w = s.veld[n - 1 - i].w;
  long double mean = 0, var = 0;
  for (std::size_t i = 0; i < n; ++i) mean += s.veld[i].w;
  mean /= n;
  for (std::size_t i = 0; i < n; ++i) var += (s.veld[i].w - mean) * (s.veld[i].w - mean);
  const double spread = double(std::sqrt(var / n));
  const Diagnostics a = computeDiagnostics(s, p), b = computeDiagnostics(reversed, p);
  ASSERT_GT(spread, 0.3);
  EXPECT_NEAR(a.densityStd, spread, 1e-12 * spread);
  EXPECT_NEAR(b.densityStd, spread, 1e-12 * spread);
  EXPECT_NEAR(a.densityMean, double(mean), 1e-12 * 1000);
}
