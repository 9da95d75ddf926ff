// The Z pass across ranks: after maintenance every global pillar is sorted by (z, id) exactly as
// one rank sorts it, each particle sits on exactly one rank, none is lost or duplicated.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>
#include <unordered_map>

#include "kernels/cpu_kernels.hpp"
#include "kernels/sort_keys.hpp"
#include "src/ngrid_solver.hpp"
#include "src/scene.hpp"
#include "src/simulation.hpp"
#include "test_mpi_util.hpp"

using namespace ngrid;

namespace {

// The first pillar out of (z, id) order, or -1.
long long firstUnsortedPillar(const HostState& g) {
  const std::size_t layer = std::size_t(g.dims.nx) * g.dims.ny;
  for (std::size_t p = 0; p < layer; ++p)
    for (int k = 1; k < g.dims.nz; ++k) {
      const std::size_t a = p + layer * (k - 1), b = p + layer * k;
      if (!keyLess(g.posp[a].z, g.id[a], g.posp[b].z, g.id[b])) return (long long)p;
    }
  return -1;
}

// Every id of the grid, real and filler, exactly once.
bool idsArePermutation(const HostState& g) {
  std::vector<std::uint32_t> ids = g.id;
  std::sort(ids.begin(), ids.end());
  for (std::size_t c = 0; c < ids.size(); ++c)
    if (ids[c] != c) return false;
  return true;
}

}  // namespace

TEST(MpiZSort, EveryGlobalPillarIsSortedAfterMaintenanceEveryStep) {
  const Comm c = test::world();
  // A dam break stirred: z jittered by up to 0.3 spacings and velocities by up to 2 m/s, so that
  // particles overtake each other in z and cross the slab boundaries.
  const Scene sc = defaultScene({"physics.model=mueller", "physics.spacing=0.025", "grid.relayout_check_every=0"});
  Simulation sim(sc, test::distributedOptions(c, 12));
  test::stir(sim, sc.spacing);
  NgridSolver& s = *sim.ngridSolver();
  std::unordered_map<std::uint32_t, int> owner;
  long long crossings = 0, rounds = 0;
  for (int step = 0; step < 60; ++step) {
    s.maintain();
    // Who owns what, checked on rank 0 from the gathered slabs, each tagged with its rank.
    const HostState mine = sim.fetchLocal();
    const HostState g = sim.fetch();
    std::vector<int> rankOf;
    {
      const int n = int(mine.size());
      std::vector<int> counts(std::size_t(c.size)), offsets(std::size_t(c.size));
      MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, c.comm);
      if (c.root()) {
        int total = 0;
        for (int r = 0; r < c.size; ++r) offsets[r] = std::exchange(total, total + counts[r]);
        rankOf.resize(std::size_t(total));
      }
      std::vector<int> me(mine.size(), c.rank);
      MPI_Gatherv(me.data(), n, MPI_INT, rankOf.data(), counts.data(), offsets.data(), MPI_INT, 0, c.comm);
    }
    rounds += s.takeCounters().zsort.rounds;
    bool ok = true;
    if (c.root()) {
      ok = g.size() == sim.dims().cells() && idsArePermutation(g);
      EXPECT_TRUE(ok) << "step " << step << ": a particle was lost or duplicated";
      const long long bad = firstUnsortedPillar(g);
      EXPECT_EQ(bad, -1) << "step " << step;
      ok = ok && bad < 0;
      // The same grid as one rank's Z pass leaves: sorting again moves nothing.
      HostState again = g;
      EXPECT_EQ(cpu::sortLines(again.view(), again.dims, 2, 0, again.dims.nz), 0u) << "step " << step;
      for (std::size_t i = 0; ok && i < g.size(); ++i) {
        if (!isActive(g.id[i], g.nReal)) continue;
        auto [it, fresh] = owner.try_emplace(g.id[i], rankOf[i]);
        if (!fresh && it->second != rankOf[i]) {
          ++crossings;
          it->second = rankOf[i];
        }
      }
    }
    MPI_Bcast(&ok, 1, MPI_CXX_BOOL, 0, c.comm);
    if (!ok) break;
    s.simulate();
  }
  if (c.root())
    std::printf("[          ] %lld slab crossings, %lld merge rounds in 60 steps on %d ranks\n", crossings, rounds,
                c.size);
  if (c.root() && c.size > 1) {
    EXPECT_GT(crossings, 0) << "no particle crossed a slab boundary: the test shows nothing";
    EXPECT_GT(rounds, 0);
  }
}

TEST(MpiZSort, ScrambledPillarsEndInTheSingleRankOrder) {
  // Every pillar's z values shuffled: particles must travel across several slabs, over several
  // rounds, and still end exactly where one rank's pillar sort puts them.
  const Comm c = test::world();
  Simulation sim(defaultScene({"physics.model=mueller", "physics.spacing=0.025", "grid.relayout_check_every=0"}), test::distributedOptions(c, 12));
  HostState g = sim.fetch();
  HostState expected;
  if (c.root()) {
    std::mt19937 rng(7);
    const std::size_t layer = std::size_t(g.dims.nx) * g.dims.ny;
    for (std::size_t p = 0; p < layer; ++p)
      for (int k = g.dims.nz - 1; k > 0; --k) {
        const std::size_t a = p + layer * std::size_t(k), b = p + layer * std::size_t(rng() % std::uint32_t(k + 1));
        std::swap(g.posp[a], g.posp[b]);
        std::swap(g.veld[a], g.veld[b]);
        std::swap(g.id[a], g.id[b]);
      }
    expected = g;
    cpu::sortLines(expected.view(), expected.dims, 2, 0, expected.dims.nz);
  }
  sim.restore(RunPoint{}, g);
  NgridSolver& s = *sim.ngridSolver();
  NgridBackend& b = s.backend();
  b.sortLines(2, s.halo().ownBegin(), s.halo().ownEnd());
  const int rounds = s.zsort().sort(b);
  if (c.size > 1) EXPECT_GT(rounds, 1);
  const HostState got = sim.fetch();
  if (c.root()) EXPECT_TRUE(test::sameState(got, expected));
}
