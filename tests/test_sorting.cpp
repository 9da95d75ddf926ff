// The neighbourhood grid's order: lines sorted by (key, id), every particle exactly once, fillers
// inactive at +inf, and a placement that does not depend on the input order.
#include <gtest/gtest.h>

#include <random>
#include <set>

#include "kernels/cpu_kernels.hpp"
#include "kernels/sort_keys.hpp"
#include "src/grid_layout.hpp"
#include "test_util.hpp"

using namespace ngrid;
using test::Cloud;

namespace {

// Whether every line along `axis` is sorted by (key, id).
bool linesSorted(const HostState& s, int axis) {
  const GridDims g = s.dims;
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        int q[3] = {i, j, k};
        if (q[axis] == 0) continue;
        int p[3] = {i, j, k};
        --p[axis];
        const std::size_t a = g.index(p[0], p[1], p[2]), b = g.index(i, j, k);
        if (keyLess(axisKey(s.posp[b], axis), s.id[b], axisKey(s.posp[a], axis), s.id[a])) return false;
      }
  return true;
}

void expectEachParticleOnce(const HostState& s) {
  ASSERT_EQ(s.size(), s.dims.cells());
  std::vector<int> seen(s.size(), 0);
  for (std::size_t c = 0; c < s.size(); ++c) {
    ASSERT_LT(s.id[c], s.size());
    ++seen[s.id[c]];
    if (!isActive(s.id[c], s.nReal)) {
      EXPECT_TRUE(std::isinf(s.posp[c].x) && std::isinf(s.posp[c].y) && std::isinf(s.posp[c].z));
    }
  }
  for (std::size_t i = 0; i < seen.size(); ++i) ASSERT_EQ(seen[i], 1) << "id " << i;
}

}  // namespace

TEST(Sorting, PlacementSortsEveryLineAndHoldsEachParticleOnce) {
  for (Cloud kind : {Cloud::Lattice, Cloud::Random, Cloud::Clustered}) {
    HostState s = test::makeCloud(kind, 13, 0.01f, 3);  // 2197 particles: fillers and odd line lengths
    const GridDims d = chooseGridDims(s, 0.01);
    placeInGrid(s, d);
    EXPECT_EQ(s.dims, d);
    EXPECT_LT(d.cells() - s.nReal, std::size_t(d.nx) * d.ny) << "fillers must take less than one layer";
    for (int axis = 0; axis < 3; ++axis) EXPECT_TRUE(linesSorted(s, axis)) << "axis " << axis;
    expectEachParticleOnce(s);
  }
}

TEST(Sorting, PlacementDoesNotDependOnInputOrder) {
  HostState a = test::makeCloud(Cloud::Random, 11, 0.01f, 5);
  HostState b = a;
  test::shuffle(b, 99);
  const GridDims d = chooseGridDims(a, 0.01);
  EXPECT_EQ(d, chooseGridDims(b, 0.01));
  placeInGrid(a, d);
  placeInGrid(b, d);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t c = 0; c < a.size(); ++c) ASSERT_EQ(a.id[c], b.id[c]) << "cell " << c;
}

TEST(Sorting, EachPassSortsItsLinesAndKeepsEveryParticle) {
  HostState s = test::makeCloud(Cloud::Lattice, 12, 0.01f, 11);
  placeInGrid(s, GridDims{17, 9, 12});  // line lengths 17, 9 and 12: not powers of two
  std::mt19937 rng(4);
  std::normal_distribution<float> kick(0.0f, 0.006f);
  for (int round = 0; round < 5; ++round) {
    for (std::size_t c = 0; c < s.size(); ++c)
      if (isActive(s.id[c], s.nReal)) {
        s.posp[c].x += kick(rng);
        s.posp[c].y += kick(rng);
        s.posp[c].z += kick(rng);
      }
    for (int axis = 0; axis < 3; ++axis) {
      cpu::sortLines(s.view(), s.dims, axis, 0, s.dims.nz);
      EXPECT_TRUE(linesSorted(s, axis)) << "axis " << axis << " round " << round;
    }
    expectEachParticleOnce(s);
  }
}

TEST(Sorting, NegativeZeroEqualsPositiveZeroAndTiesGoById) {
  HostState s;
  s.nReal = 4;
  s.dims = {4, 1, 1};
  const float xs[4] = {0.0f, -0.0f, 0.0f, -1.0f};
  const std::uint32_t ids[4] = {3, 1, 2, 0};
  for (int c = 0; c < 4; ++c) {
    s.posp.push_back({xs[c], 0, 0, 0});
    s.veld.push_back({0, 0, 0, 0});
    s.id.push_back(ids[c]);
  }
  cpu::sortLines(s.view(), s.dims, 0, 0, 1);
  EXPECT_EQ(s.id, (std::vector<std::uint32_t>{0, 1, 2, 3}));
}

TEST(Sorting, SortLinesReportsOnlyLinesThatMoved) {
  HostState s = test::makeCloud(Cloud::Lattice, 8, 0.01f, 2);
  placeInGrid(s, chooseGridDims(s, 0.01));
  for (int axis = 0; axis < 3; ++axis) EXPECT_EQ(cpu::sortLines(s.view(), s.dims, axis, 0, s.dims.nz), 0u);
  std::swap(s.posp[0], s.posp[1]);
  std::swap(s.id[0], s.id[1]);
  EXPECT_EQ(cpu::sortLines(s.view(), s.dims, 0, 0, s.dims.nz), 1u);
}

TEST(Sorting, GridFollowsTheFluidFootprint) {
  // A 128 x 32 x 8 block gets a 128 x 32 x 8 grid; a cube gets a cube.
  EXPECT_EQ(gridDimsForFootprint(128 * 32 * 8, 1.28, 0.32, 0.01), (GridDims{128, 32, 8}));
  EXPECT_EQ(gridDimsForFootprint(32 * 32 * 32, 0.32, 0.32, 0.01), (GridDims{32, 32, 32}));
  // At least minNz layers even for a sheet one particle thick.
  const GridDims thin = gridDimsForFootprint(1000, 1.0, 1.0, 0.01, 4);
  EXPECT_GE(thin.nz, 4);
  EXPECT_GE(thin.cells(), 1000u);
  EXPECT_TRUE(gridShapeDrifted(GridDims{32, 32, 32}, GridDims{128, 32, 8}, 0.25));
  EXPECT_FALSE(gridShapeDrifted(GridDims{32, 32, 32}, GridDims{34, 31, 32}, 0.25));
}
