// Recall of the stencil against brute force, on lattice, random and clustered inputs, and the
// re-layout that brings a spread block back to full recall.
#include <gtest/gtest.h>

#include "src/grid_layout.hpp"
#include "src/recall.hpp"
#include "src/relayout.hpp"
#include "test_util.hpp"

using namespace ngrid;
using test::Cloud;

namespace {

// Recall by brute force over every particle: the reference for measureRecall.
double bruteRecall(const HostState& s, const std::vector<CellOffset>& st, float h) {
  long long found = 0, truth = 0;
  const GridDims g = s.dims;
  const float h2 = h * h;
  for (std::size_t c = 0; c < s.size(); ++c) {
    if (!isActive(s.id[c], s.nReal)) continue;
    truth += (long long)test::bruteNeighbours(s, c, h).size();
    const int i = int(c % g.nx), j = int((c / g.nx) % g.ny), k = int(c / (std::size_t(g.nx) * g.ny));
    for (const CellOffset& o : st) {
      const int ii = i + o.di, jj = j + o.dj, kk = k + o.dk;
      if (ii < 0 || jj < 0 || kk < 0 || ii >= g.nx || jj >= g.ny || kk >= g.nz) continue;
      const std::size_t n = g.index(ii, jj, kk);
      if (n == c || !isActive(s.id[n], s.nReal)) continue;
      const float dx = s.posp[c].x - s.posp[n].x, dy = s.posp[c].y - s.posp[n].y, dz = s.posp[c].z - s.posp[n].z;
      found += dx * dx + dy * dy + dz * dz < h2;
    }
  }
  return truth ? double(found) / double(truth) : 1.0;
}

}  // namespace

TEST(Recall, MeasureMatchesBruteForce) {
  const auto st = buildStencil(StencilSpec{});
  for (Cloud kind : {Cloud::Lattice, Cloud::Random, Cloud::Clustered}) {
    HostState s = test::makeCloud(kind, 12, 0.01f, 21);
    placeInGrid(s, chooseGridDims(s, 0.01));
    const RecallStats r = measureRecall(s, st, 0.02f, 0);  // every particle
    EXPECT_EQ(r.samples, int(s.nReal));
    EXPECT_NEAR(r.recall, bruteRecall(s, st, 0.02f), 1e-12);
  }
}

// Floors for the default stencil (radius 4, clipped to the ellipsoid: 389 cells), h = 2 spacings.
// Measured (README "Stencil"): jittered lattice 1.000, uniform random 0.92, Gaussian clusters 0.64.
// A fluid is much nearer the jittered lattice; the clusters (eight blobs of 512 particles with a
// spread of two spacings) are the worst case, since one particle per cell cannot follow density.
TEST(Recall, DefaultStencilOnLatticeRandomAndClusteredInput) {
  const auto st = buildStencil(StencilSpec{});
  EXPECT_EQ(st.size(), 389u);
  struct Case {
    Cloud kind;
    double floor;
  } cases[] = {{Cloud::Lattice, 0.999}, {Cloud::Clustered, 0.60}, {Cloud::Random, 0.80}};
  for (const Case& c : cases) {
    HostState s = test::makeCloud(c.kind, 16, 0.01f, 8);
    placeInGrid(s, chooseGridDims(s, 0.01));
    const RecallStats r = measureRecall(s, st, 0.02f, 0);
    EXPECT_GE(r.recall, c.floor) << "cloud " << int(c.kind);
    EXPECT_GT(r.truth, 0);
  }
}

TEST(Recall, SpreadBlockIsReLaidToFullRecall) {
  // A 128 x 32 x 8 lattice block laid into the 32 x 32 x 32 grid of the cube it spread from keeps
  // about a third of its neighbours; re-laid to the block's own shape it keeps them all.
  HostState s;
  int id = 0;
  const float sp = 0.01f;
  for (int k = 0; k < 8; ++k)
    for (int j = 0; j < 32; ++j)
      for (int i = 0; i < 128; ++i, ++id) {
        s.posp.push_back({(i + 0.5f) * sp + 1e-4f * float((id * 7) % 13), (j + 0.5f) * sp + 1e-4f * float((id * 5) % 11),
                          (k + 0.5f) * sp + 1e-4f * float((id * 3) % 7), 0});
        s.veld.push_back({0, 0, 0, 1000});
        s.id.push_back(std::uint32_t(id));
      }
  s.nReal = std::uint32_t(id);
  const auto st = buildStencil(StencilSpec{});
  placeInGrid(s, GridDims{32, 32, 32});
  const double before = measureRecall(s, st, 2 * sp, 2048).recall;
  EXPECT_LT(before, 0.7);
  const GridDims ideal = chooseGridDims(s, sp);
  EXPECT_NEAR(ideal.nx, 128, 1);  // the jitter widens the measured extent by a fraction of a spacing
  EXPECT_EQ(ideal.ny, 32);
  EXPECT_EQ(ideal.nz, 8);
  EXPECT_TRUE(gridShapeDrifted(s.dims, ideal, 0.25));
  const RelayoutChoice r = bestRelayout(s, ideal, st, 2 * sp, 2048);
  EXPECT_EQ(r.state.dims, ideal);
  EXPECT_GE(r.recall, 0.99);
  EXPECT_GE(measureRecall(r.state, st, 2 * sp, 0).recall, 0.99);
}
