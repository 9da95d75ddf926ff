// The particle kind (kernels/particle_code.hpp) travels with its particle: through the slab transfer
// (a stirred state scattered back over the ranks), the steps' halo exchanges and the gather, every
// particle keeps the kind setup gave it, on any rank count.
#include <gtest/gtest.h>

#include <numeric>

#include "mpi/collective.hpp"
#include "src/ngrid_solver.hpp"
#include "src/scene.hpp"
#include "src/simulation.hpp"
#include "test_kinds.hpp"
#include "test_mpi_util.hpp"

using namespace ngrid;

namespace {

long long total(const std::vector<long long>& v) { return std::accumulate(v.begin(), v.end(), 0LL); }

// Layers [k, k + n) of buffer A, counted.
test::KindCensus layerKinds(Simulation& sim, int k, int n) {
  HostState h;
  sim.ngridSolver()->backend().getLayers(Buffer::A, k, n, h);
  h.nReal = sim.particles();
  return test::kindCensus(h, sim.params().nFluid);
}

}  // namespace

TEST(MpiKinds, TheKindTravelsWithItsParticleThroughSlabsHalosAndTheGather) {
  const Comm c = test::world();
  Simulation sim(defaultScene({"physics.spacing=0.025"}), test::distributedOptions(c, 12));
  const std::uint32_t nFluid = sim.params().nFluid, nBound = sim.particles() - nFluid;
  ASSERT_GT(nBound, 0u);
  test::stir(sim, 0.025);  // across the slab boundaries, back in through the slab transfer
  for (int i = 0; i < 5; ++i) sim.advance();
  // Owned: each particle once over the ranks, of the kind it was made.
  const test::KindCensus own = test::kindCensus(sim.fetchLocal(), nFluid);
  EXPECT_EQ(own.wrong, 0);
  EXPECT_EQ(total(allGather(c, own.fluid)), nFluid);
  EXPECT_EQ(total(allGather(c, own.boundary)), nBound);
  // Halos: each neighbour's layers, the walls' particles among them, of their kinds.
  NgridSolver& s = *sim.ngridSolver();
  s.halo().exchange(s.backend(), Buffer::A, HaloFields::All);
  const SlabDecomposition& d = s.layout();
  const int below = d.haloBelow(c.rank), above = d.haloAbove(c.rank);
  for (const auto& [k, n] : {std::make_pair(0, below), std::make_pair(s.halo().ownEnd(), above)}) {
    if (n == 0) continue;
    const test::KindCensus h = layerKinds(sim, k, n);
    EXPECT_EQ(h.wrong, 0) << "halo at layer " << k;
    EXPECT_GT(h.boundary, 0) << "the tank's walls cross every layer";
  }
  // Gathered on rank 0.
  const HostState g = sim.fetch();
  if (!c.root()) return;
  const test::KindCensus all = test::kindCensus(g, nFluid);
  EXPECT_EQ(all.wrong, 0);
  EXPECT_EQ(all.fluid, nFluid);
  EXPECT_EQ(all.boundary, nBound);
}
