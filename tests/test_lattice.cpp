// boundary.lattice: with "box" (the default) the fluid, the walls and the solids share one lattice, so every fluid
// particle lies exactly one spacing from its nearest boundary particle wherever the scene's lengths
// are no multiple of the spacing; with "blocks" (the layout before, still selectable) they need not (SPHERIC 2's column
// against its x+ wall: 0.8 spacings at dp 0.01).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "src/scene.hpp"
#include "src/setup.hpp"

using namespace ngrid;

namespace {

// A slice of SPHERIC 2's tank at dp 0.01: the column's x extent (1.992 to 3.22 there, 0.8 spacings
// short of the x+ wall's first layer on its own lattice), a box whose y and z spans are no multiple
// of the spacing, and a solid inside the column with off-lattice faces.
const char* kScene = R"(
[box]
min = [2.9, 0.0, 0.0]
max = [3.22, 0.1007, 0.12]
[[fluid]]
min = [2.992, 0.0, 0.0]
max = [3.22, 0.1007, 0.0553]
[[solid]]
min = [3.0415, 0.0305, 0.0]
max = [3.1, 0.07, 0.0335]
[physics]
spacing = 0.01
)";

struct Gaps {
  double nearest = 1e30;  // over the fluid particles: the least distance to a boundary particle
  // fluid particles whose nearest boundary particle is neither one spacing away nor a diagonal's
  // sqrt(2) or more: closer, or in the gap between one and 1.35 spacings
  long odd = 0;
  double offLattice = 0;                // the largest distance of any particle from the box's lattice, in spacings
};

Gaps gapsOf(const Scene& sc) {
  const HostState s = fillScene(sc, derivePhysics(sc), std::size_t(1) << 24);
  Gaps g;
  const double dp = sc.spacing;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double c[3] = {s.posp[i].x, s.posp[i].y, s.posp[i].z};
    for (int a = 0; a < 3; ++a) {
      const double u = (c[a] - sc.boxMin[a]) / dp - 0.5;
      g.offLattice = std::max(g.offLattice, std::fabs(u - std::round(u)));
    }
  }
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (kindOf(s.id[i]) != ParticleKind::Fluid) continue;
    double best = 1e30;
    for (std::size_t j = 0; j < s.size(); ++j) {
      if (kindOf(s.id[j]) != ParticleKind::Boundary) continue;
      const double dx = double(s.posp[i].x) - s.posp[j].x, dy = double(s.posp[i].y) - s.posp[j].y,
                   dz = double(s.posp[i].z) - s.posp[j].z;
      best = std::min(best, dx * dx + dy * dy + dz * dz);
    }
    best = std::sqrt(best);
    g.nearest = std::min(g.nearest, best);
    if (best < 0.999 * dp || (best > 1.001 * dp && best < 1.35 * dp)) ++g.odd;
  }
  return g;
}

}  // namespace

TEST(Lattice, OnTheBoxLatticeEveryFluidParticleBesideABoundaryLiesOneSpacingFromIt) {
  const Scene sc = parseScene(kScene, "test.toml", {});
  EXPECT_EQ(sc.lattice, Lattice::Box) << "the default";
  const double dp = sc.spacing;
  // The faces moved to the nearest cell face of the lattice from box.min.
  EXPECT_NEAR(sc.boxMax[1], 0.10, 1e-12);
  EXPECT_NEAR(sc.boxMax[2], 0.12, 1e-12);
  EXPECT_NEAR(sc.fluid[0].min[0], 2.99, 1e-12);
  EXPECT_NEAR(sc.fluid[0].max[2], 0.06, 1e-12);
  EXPECT_NEAR(sc.solids[0].min[0], 3.04, 1e-12);
  EXPECT_NEAR(sc.solids[0].max[2], 0.03, 1e-12);
  const Gaps g = gapsOf(sc);
  EXPECT_LT(g.offLattice, 1e-4) << "every particle on the box's lattice";
  EXPECT_NEAR(g.nearest, dp, 1e-6 * dp);
  EXPECT_EQ(g.odd, 0) << "fluid beside a wall or the solid one spacing from it";
}

TEST(Lattice, OnTheirOwnLatticesTheBlocksLeaveOtherGaps) {
  const Scene sc = parseScene(kScene, "test.toml", {"boundary.lattice=blocks"});
  EXPECT_EQ(sc.boxMax[1], 0.1007) << "nothing moved";
  const Gaps g = gapsOf(sc);
  EXPECT_GT(g.offLattice, 0.1);
  EXPECT_LT(g.nearest, 0.9 * sc.spacing) << "the column ends 0.8 spacings from the x+ wall's first layer";
  EXPECT_GT(g.odd, 100);
}

TEST(Lattice, AnUnknownLatticeIsRefusedNamingTheChoices) {
  try {
    parseScene(kScene, "test.toml", {"boundary.lattice=grid"});
    FAIL() << "accepted boundary.lattice = grid";
  } catch (const std::exception& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("boundary.lattice"), std::string::npos) << m;
    EXPECT_NE(m.find("box"), std::string::npos) << m;
  }
}
