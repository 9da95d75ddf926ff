// The particle code (kernels/particle_code.hpp): the kind and the id round-trip through one word,
// exclusion keeps both, the sorts' order is the ids' alone, the physics' tests read the kind, setup
// tags what it makes, and an id beyond the range is refused where particles and cells get ids.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "kernels/particle_code.hpp"
#include "kernels/particle_fields.hpp"
#include "kernels/sort_keys.hpp"
#include "src/grid_layout.hpp"
#include "src/scene.hpp"
#include "src/setup.hpp"
#include "test_kinds.hpp"

using namespace ngrid;

namespace {

static_assert(kindOf(makeCode(ParticleKind::Boundary, 7u)) == ParticleKind::Boundary, "constexpr: the kind");
static_assert(idOf(makeCode(ParticleKind::Boundary, 7u)) == 7u, "constexpr: the id");
static_assert(kIdLimit == (std::uint64_t(1) << 30), "30 bits of id");

const std::uint32_t kIds[] = {0u, 1u, 12345u, 1u << 20, std::uint32_t(kIdLimit - 1)};
const ParticleKind kKinds[] = {ParticleKind::Fluid, ParticleKind::Boundary};

void expectThrowWith(void (*f)(), const std::string& part) {
  try {
    f();
    ADD_FAILURE() << "no error; expected one with \"" << part << "\"";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(ParticleCode, EveryKindAndIdRoundTrips) {
  for (ParticleKind k : kKinds)
    for (std::uint32_t id : kIds) {
      const std::uint32_t code = makeCode(k, id);
      EXPECT_EQ(kindOf(code), k) << id;
      EXPECT_EQ(idOf(code), id);
      EXPECT_FALSE(isExcluded(code));
      // Excluded: still the same particle, of the same kind.
      const std::uint32_t out = excludedCode(code);
      EXPECT_TRUE(isExcluded(out));
      EXPECT_EQ(kindOf(out), k);
      EXPECT_EQ(idOf(out), id);
      EXPECT_EQ(checkedCode(k, id), code);
    }
  // A fluid particle's code is its id: the plain ids of before, bit for bit.
  for (std::uint32_t id : kIds) EXPECT_EQ(makeCode(ParticleKind::Fluid, id), id);
  EXPECT_NE(makeCode(ParticleKind::Boundary, 5u), 5u);
}

TEST(ParticleCode, ThePhysicsTestsReadTheKindAndTheSortsTheIdAlone) {
  SphParams p;
  p.nReal = 100;
  p.nFluid = 60;  // a count now: the kind says which is which
  const std::uint32_t fluid = makeCode(ParticleKind::Fluid, 70), wall = makeCode(ParticleKind::Boundary, 10);
  EXPECT_TRUE(isFluid(fluid, p));
  EXPECT_FALSE(isBoundary(fluid, p));
  EXPECT_TRUE(isBoundary(wall, p));
  EXPECT_FALSE(isFluid(wall, p));
  for (std::uint32_t out : {excludedCode(fluid), excludedCode(wall), 100u, 150u}) {  // excluded, void, filler
    EXPECT_TRUE(isFiller(out, p)) << out;
    EXPECT_FALSE(isFluid(out, p) || isBoundary(out, p)) << out;
  }
  EXPECT_TRUE(holdsParticle(excludedCode(wall), p.nReal));
  EXPECT_FALSE(holdsParticle(150u, p.nReal));
  // Equal keys: the lower id first, whatever the kinds; excluded particles after every cell.
  const std::uint32_t voidCell = 100u;
  EXPECT_TRUE(keyLess(1.0f, makeCode(ParticleKind::Boundary, 99), 1.0f, voidCell));
  EXPECT_FALSE(keyLess(1.0f, voidCell, 1.0f, makeCode(ParticleKind::Boundary, 99)));
  EXPECT_TRUE(keyLess(1.0f, makeCode(ParticleKind::Fluid, 3), 1.0f, makeCode(ParticleKind::Boundary, 4)));
  EXPECT_TRUE(keyLess(1.0f, makeCode(ParticleKind::Boundary, 3), 1.0f, makeCode(ParticleKind::Fluid, 4)));
  EXPECT_TRUE(keyLess(1.0f, 150u, 1.0f, excludedCode(makeCode(ParticleKind::Fluid, 0))));
}

TEST(ParticleCode, TheFieldsNameTheFourthSlots) {
  Vec4 posp{1, 2, 3, 4}, veld{5, 6, 7, 8};
  EXPECT_EQ(statePressure(posp), 4.0f);
  EXPECT_EQ(stateDensity(veld), 8.0f);
  stateDensity(veld) = 1000.0f;
  statePressure(posp) = -1.0f;
  EXPECT_EQ(veld.w, 1000.0f);
  EXPECT_EQ(posp.w, -1.0f);
  EXPECT_EQ(densityRate(Vec4{0, 0, 0, 3.5f}), 3.5f);
  static_assert(sizeof(Vec4) == 16, "the layout stays the float4's");
}

TEST(ParticleCode, SetupTagsTheBoundaryParticlesItMakes) {
  const Scene sc = defaultScene({"physics.spacing=0.05"});
  const DerivedPhysics d = derivePhysics(sc);
  const HostState s = fillScene(sc, d, std::size_t(1) << 30);
  ASSERT_GT(s.nBound, 0u);
  const test::KindCensus k = test::kindCensus(s, s.nFluid());
  EXPECT_EQ(k.boundary, s.nBound);
  EXPECT_EQ(k.fluid, s.nFluid());
  EXPECT_EQ(k.wrong, 0);
  for (std::size_t c = 0; c < s.size(); ++c) EXPECT_EQ(idOf(s.id[c]), c) << "ids in fill order";
}

TEST(ParticleCode, AnIdBeyondTheRangeIsRefusedWithTheLimit) {
  expectThrowWith([] { checkedCode(ParticleKind::Fluid, kIdLimit); }, "exceed the id range (1073741824");
  expectThrowWith([] { checkedCode(ParticleKind::Boundary, std::uint64_t(1) << 31); }, "particle id 2147483648");
  expectThrowWith([] { requireIdsFit(kIdLimit + 1, "a grid"); }, "a grid: 1073741825 ids exceed the id range");
  EXPECT_NO_THROW(requireIdsFit(kIdLimit, "a grid"));
  // The scene: 2 10^9 lattice points fit memory (no limit here) but not the id range, refused before any loop.
  expectThrowWith(
      [] {
        Scene s = defaultScene({"physics.model=mueller"});
        double volume = 1;
        for (int a = 0; a < 3; ++a) volume *= s.boxMax[a] - s.boxMin[a];
        s.spacing = std::cbrt(volume / 2e9);
        for (FluidBlock& b : s.fluid) b.min = s.boxMin, b.max = s.boxMax;
        countParticles(s, DerivedPhysics{false}, std::size_t(-1));
      },
      "exceed the id range");
  // The grid: its fillers take ids too, so a grid of more cells than ids is refused before it is made.
  expectThrowWith(
      [] {
        HostState s;
        s.nReal = 1;
        s.resize(1);
        placeInGrid(s, GridDims{1024, 1024, 1025});
      },
      "ids exceed the id range");
}
