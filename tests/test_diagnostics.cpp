// The run's diagnostics (src/diagnostics.hpp): which fluid particles count as past a wall.
#include <gtest/gtest.h>

#include "kernels/particle_code.hpp"
#include "src/diagnostics.hpp"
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
