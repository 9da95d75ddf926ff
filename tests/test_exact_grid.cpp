// The exact neighbourhood grid (run.neighbors = "grid") evaluates every pair within the support,
// at every step of adversarial runs: the pairs its interaction evaluates (its own candidates, kept by
// the pair terms' test) equal those of a brute-force search over all pairs, and the comparator's.
#include <gtest/gtest.h>

#include <algorithm>
#include <utility>
#include <vector>

#include "kernels/cpu_exact.hpp"
#include "kernels/cpu_kernels.hpp"
#include "kernels/wcsph_math.hpp"
#include "src/simulation.hpp"
#include "src/solver.hpp"
#include "test_pairs.hpp"

namespace ngrid {
namespace {

using test::brutePairs;
using test::Pairs;

// The pairs the exact grid evaluates on a state laid in its grid (what the step's search sees).
Pairs gridPairs(const HostState& s, const Simulation& sim, std::size_t* split = nullptr) {
  cpu::ExactSearch x;
  x.spec = sim.gridSearch().exact;
  cpu::buildExactSearch(s.cview(), s.dims, sim.params(), x);
  if (split) *split = x.splitBricks;
  Pairs out = cpu::exactPairs(s.cview(), s.dims, x, 0, s.dims.nz, sim.params());
  std::sort(out.begin(), out.end());
  return out;
}

// The pairs the comparator (a cell list of cells of the support) visits and the pair terms keep.
Pairs comparatorPairs(const HostState& s, const Scene& sc, const Simulation& sim) {
  const SphParams& p = sim.params();
  const UniformGridSpec u = uniformGridFor(sc, p.h, (sim.physics().boundaryLayers + 1) * sc.spacing);
  HostState sorted = realParticles(s);
  HostState from = sorted;
  std::vector<std::uint32_t> start(u.cells()), end(u.cells()), scratch(sorted.size());
  cpu::uniformBuild(from.cview(), sorted.view(), sorted.size(), u, start.data(), end.data(), scratch.data());
  Pairs out;
  for (std::size_t c = 0; c < sorted.size(); ++c)
    forEachUniformNeighbour(u, start.data(), end.data(), sorted.posp[c], [&](std::uint32_t n) {
      if (pairTermsCount(sorted.posp[c], sorted.id[c], sorted.posp[n], sorted.id[n], p))
        out.push_back({sorted.id[c], sorted.id[n]});
    });
  std::sort(out.begin(), out.end());
  return out;
}

// The CUDA kernel's warps (8 x 4 cells) scan the bins of their box and keep the entries within reach
// of it; each lane must then find exactly what its particle's own search finds: the same cells tested
// and the same pairs (the warp's entries hold every entry within reach of each of its particles).
void expectWarpsSeeTheSearch(const HostState& s, const Simulation& sim, int step) {
  cpu::ExactSearch x;
  x.spec = sim.gridSearch().exact;
  cpu::buildExactSearch(s.cview(), s.dims, sim.params(), x);
  const cpu::SearchCounts c = cpu::exactSearchCounts(s.cview(), s.dims, x, 0, s.dims.nz, sim.params());
  const cpu::WarpCounts w = cpu::exactWarpCounts(s.cview(), s.dims, x, 0, s.dims.nz, sim.params());
  EXPECT_EQ(w.lanes, (long long)sim.particles()) << "step " << step;
  EXPECT_EQ(w.laneCells, c.candidates) << "step " << step;
  EXPECT_EQ(w.lanePairs, c.pairs) << "step " << step;
  EXPECT_LE(w.laneEntries, w.nearWarp * 32) << "step " << step;
  EXPECT_LE(w.nearWarp, w.scanned) << "step " << step;
  EXPECT_GE(w.maxPairs * 32, w.lanePairs) << "step " << step;  // the largest lane of each warp, 32 lanes at most
  // The CUDA kernels offer a warp only the entries of use to one of its lanes (WarpBoxes::useful):
  // every pair lies in one of those.
  EXPECT_LE(w.nearUsable, w.nearWarp) << "step " << step;
  EXPECT_EQ(w.usablePairs, w.lanePairs) << "the entries a warp skips hold pairs, step " << step;
  EXPECT_LE(w.boundaryNear, w.nearWarp) << "step " << step;
}

struct Checked {
  long steps = 0, splitSteps = 0;
  std::size_t pairs = 0;
};

// Runs `steps` steps of the scene on the exact grid and compares its pairs with the brute force and
// the comparator before the first step and after every step.
Checked checkEveryStep(const std::string& toml, int steps, const std::vector<std::string>& sets = {}) {
  const Scene sc = parseScene(toml, "<exact grid test>", sets);
  SimulationOptions opt;
  opt.backend = "cpu";
  Simulation sim(sc, opt);
  EXPECT_EQ(sim.search(), NeighbourSearch::Grid);
  Checked r;
  for (int n = 0; n <= steps; ++n) {
    if (n > 0) sim.advance();
    const HostState s = sim.fetch();
    std::size_t split = 0;
    const Pairs grid = gridPairs(s, sim, &split);
    const Pairs brute = brutePairs(s, sim.params());
    EXPECT_EQ(grid.size(), brute.size()) << "step " << n;
    EXPECT_TRUE(grid == brute) << "the exact grid's pairs differ from the brute force's at step " << n;
    EXPECT_TRUE(comparatorPairs(s, sc, sim) == brute) << "the comparator's pairs differ at step " << n;
    expectWarpsSeeTheSearch(s, sim, n);
    if (grid != brute) break;
    r.pairs = std::max(r.pairs, grid.size());
    r.splitSteps += split > 0 ? 1 : 0;
    r.steps = n;
  }
  return r;
}

std::string tank(const std::string& extra) { return test::searchTestTank("exact", extra); }

// One layer of wall particles between the fluid and the void outside the tank.
TEST(ExactGrid, OneLayerWallBetweenFluidAndVoid) {
  const Checked r = checkEveryStep(tank("[boundary]\nlayers = 1\nallow_thin = true\n"
                                    "[[fluid]]\nmin = [0.0, 0.0, 0.0]\nmax = [0.12, 0.12, 0.15]\n"),
                               40);
  EXPECT_EQ(r.steps, 40);
  EXPECT_GT(r.pairs, 10000u);
}

// A block thrown at a wall at 4 m/s: it splashes against the wall and sprays.
TEST(ExactGrid, Splash) {
  const Checked r = checkEveryStep(tank("[[fluid]]\nmin = [0.12, 0.0, 0.06]\nmax = [0.24, 0.12, 0.15]\n"
                                    "velocity = [4.0, 0.0, 2.0]\n"),
                               60, {"run.end_time=1"});
  EXPECT_EQ(r.steps, 60);
}

// A jet through a gap of two spacings between two solid blocks.
TEST(ExactGrid, JetThroughANarrowGap) {
  const Checked r = checkEveryStep(tank("[[fluid]]\nmin = [0.0, 0.03, 0.06]\nmax = [0.06, 0.09, 0.12]\n"
                                    "velocity = [3.0, 0.0, 0.0]\n"
                                    "[[solid]]\nmin = [0.1, 0.0, 0.0]\nmax = [0.13, 0.045, 0.25]\n"
                                    "[[solid]]\nmin = [0.1, 0.075, 0.0]\nmax = [0.13, 0.12, 0.25]\n"),
                               60);
  EXPECT_EQ(r.steps, 60);
}

// Fluid filling a closed box to every wall (and its lid).
TEST(ExactGrid, TankAgainstABox) {
  const Checked r = checkEveryStep(tank("[boundary]\nfaces = [\"x-\", \"x+\", \"y-\", \"y+\", \"z-\", \"z+\"]\n"
                                    "[[fluid]]\nmin = [0.0, 0.0, 0.0]\nmax = [0.3, 0.12, 0.25]\n"),
                               20);
  EXPECT_EQ(r.steps, 20);
}

// Bricks whose boxes exceed the bins' assumption are split into their cells, and the pairs stay
// exact: every brick of a scene with brick_extent 0 is split (a box of two distinct points is wider
// than 0), and a splash splits some of them with the default extent.
TEST(ExactGrid, SplitBricksKeepThePairs) {
  const Checked all = checkEveryStep(tank("[grid]\nbrick_extent = [0.0, 0.0, 0.0]\n"
                                      "[[fluid]]\nmin = [0.0, 0.0, 0.0]\nmax = [0.12, 0.12, 0.15]\n"),
                                 10);
  EXPECT_EQ(all.splitSteps, 11);
  const Checked tight = checkEveryStep(tank("[grid]\nbrick_extent = [3.0, 1.0, 1.0]\nbin_size = 0.5\nbrick_cells = 16\n"
                                        "[[fluid]]\nmin = [0.12, 0.0, 0.06]\nmax = [0.24, 0.12, 0.15]\n"
                                        "velocity = [4.0, 0.0, 2.0]\n"),
                                   30);
  EXPECT_EQ(tight.steps, 30);
  EXPECT_GT(tight.splitSteps, 0);
}

}  // namespace
}  // namespace ngrid
