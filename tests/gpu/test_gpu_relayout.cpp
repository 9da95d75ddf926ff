// One rank's halo re-layout on the device (gpu.relayout_on_device, kernels/cuda/placement.cuh)
// against the host's (src/grid_layout.cpp placeInGrid, then load): the placement alone on a random
// grid of few distinct keys (ties by id, signed zeros), with fillers, void cells, an excluded
// particle and a Verlet memory, into dims of another shape; and whole runs that re-lay for halo
// spread, with the device's placement and with the host's, bit for bit. The placement is integer
// work (sorts and copies), so both builds must agree exactly.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>
#include <string>
#include <vector>

#include "gpu_test_util.hpp"
#include "kernels/backend.hpp"
#include "src/grid_layout.hpp"
#include "src/scene.hpp"
#include "src/simulation.hpp"

namespace ngrid::gputest {
namespace {

// randomGrid with some fillers made void cells (finite positions), a quarter of the particles of the
// boundary kind (the kind's bit takes no part in the order: sortRank) and one particle excluded.
HostState mixedGrid(GridDims d, std::uint32_t seed, std::size_t& voids) {
  HostState s = randomGrid(d, seed, 0.1, 16, true);
  voids = 0;
  bool excluded = false;
  for (std::size_t c = 0; c < s.size(); ++c) {
    if (!holdsParticle(s.id[c], s.nReal)) {
      if (c % 3 == 0) {
        s.posp[c] = {float(c % 7) * 0.25f, -0.0f, float(c % 5) * 0.5f, 0.0f};
        ++voids;
      }
      continue;
    }
    if (s.id[c] % 4 == 0) s.id[c] = makeCode(ParticleKind::Boundary, s.id[c]);
    if (!excluded && c > s.size() / 2) {
      s.id[c] = excludedCode(s.id[c]);
      excluded = true;
    }
  }
  return s;
}

// Buffer B of a backend, the whole grid of dims d (its positions, velocities and ids).
HostState bufferB(NgridBackend& b, GridDims d) {
  HostState out;
  out.withPrev = false;
  b.getLayers(Buffer::B, 0, d.nz, out);
  return out;
}

class GpuRelayout : public GpuTest {};

TEST_F(GpuRelayout, TheDevicePlacementIsTheHostPlacement) {
  const GridDims from{37, 11, 9};
  std::size_t voids = 0;
  const HostState start = mixedGrid(from, 5, voids);
  ASSERT_GT(voids, 0u);
  // Into a grid of another footprint (a few fillers again), and into one row of just enough cells.
  const std::size_t kept = std::size_t(start.nReal) + voids;
  for (const GridDims to : {GridDims{19, 12, int((kept + 19 * 12 - 1) / (19 * 12))}, GridDims{int(kept), 1, 1}}) {
    ASSERT_LE(to.cells(), from.cells());  // the device lays into the buffers it has, else declines
    HostState host = start;
    placeInGrid(host, to);
    auto b = makeNgridBackend(BackendKind::Cuda, 0);
    b->load(start);
    ASSERT_TRUE(b->placesInGrid());
    ASSERT_TRUE(b->placeInGrid(to));
    HostState device;
    device.withPrev = true;
    b->fetch(device);
    EXPECT_SAME_STATE(device, host);
    // Buffer B as a load of the host's placement leaves it.
    auto ref = makeNgridBackend(BackendKind::Cuda, 0);
    ref->load(host);
    const HostState deviceB = bufferB(*b, to), hostB = bufferB(*ref, to);
    ASSERT_EQ(deviceB.size(), hostB.size());
    for (std::size_t c = 0; c < hostB.size(); ++c)
      ASSERT_TRUE(sameBits(deviceB.posp[c], hostB.posp[c]) && sameBits(deviceB.veld[c], hostB.veld[c]) &&
                  deviceB.id[c] == hostB.id[c])
          << "buffer B differs at cell " << c;
    // And the comparison can fail: the placement moved cells (the same dims, another order).
    HostState moved = start;
    placeInGrid(moved, from);
    std::size_t differ = 0;
    for (std::size_t c = 0; c < moved.size(); ++c) differ += moved.id[c] != start.id[c];
    EXPECT_GT(differ, moved.size() / 2);
  }
  // A grid larger than the buffers: declined, the state as it was.
  {
    auto b = makeNgridBackend(BackendKind::Cuda, 0);
    b->load(start);
    EXPECT_FALSE(b->placeInGrid(GridDims{from.nx, from.ny, from.nz + 1}));
    HostState after;
    after.withPrev = true;
    b->fetch(after);
    EXPECT_SAME_STATE(after, start);
  }
}

TEST_F(GpuRelayout, TheDeviceFindsTheHostsExtents) {
  std::size_t voids = 0;
  HostState s = mixedGrid(GridDims{16, 9, 7}, 3, voids);
  // A non-finite coordinate on an active particle: robustExtents leaves it out, and so must the device.
  for (std::size_t c = 0; c < s.size(); ++c)
    if (isActive(s.id[c], s.nReal)) {
      s.posp[c].y = std::numeric_limits<float>::infinity();
      break;
    }
  auto b = makeNgridBackend(BackendKind::Cuda, 0);
  b->load(s);
  float lo[3], hi[3];
  const std::vector<Vec4> active = samplePositions(s, 1);
  ASSERT_EQ(b->activeExtents(lo, hi), active.size() - 1);  // the excluded particle and the infinite one left out
  double ext[3];
  robustExtents(active, 0.1, ext);
  for (int a = 0; a < 3; ++a) EXPECT_EQ(extentOf(lo[a], hi[a], 0.1), ext[a]) << "axis " << a;
  for (const int minNz : {1, 5})
    EXPECT_EQ(chooseGridDims(lo, hi, s.nReal, 0.1, minNz), chooseGridDims(active, s.nReal, 0.1, minNz));
  // And the comparison can fail: another spacing gives other extents.
  EXPECT_NE(extentOf(lo[0], hi[0], 0.2), ext[0]);
}

// The default dam break, Mueller's model on the exact grid with rz = 1: the splash spreads the layers
// past one layer of halo within a few steps, so the run re-lays again and again (at steps 10 and 60
// of 80 on the CPU).
TEST_F(GpuRelayout, OneRankReLaysOnTheDeviceAsOnTheHost) {
  std::vector<HostState> states;
  std::vector<std::vector<RelayoutRecord>> records;
  for (const char* onDevice : {"true", "false"}) {
    SimulationOptions o;
    o.backend = "cuda";
    Simulation sim(defaultScene({"physics.model=mueller", "physics.spacing=0.025", "run.neighbors=grid",
                                 "stencil.rx=1", "stencil.ry=1", "stencil.rz=1",
                                 std::string("gpu.relayout_on_device=") + onDevice}),
                   o);
    sim.restore(RunPoint{}, jitteredFluid(sim.fetch(), sim.scene().spacing, 7));
    for (int i = 0; i < 120; ++i) sim.advance();
    states.push_back(sim.fetch());
    records.push_back(sim.relayouts());
  }
  ASSERT_GE(records[0].size(), 2u) << "the run did not re-lay: the test shows nothing";
  ASSERT_EQ(records[0].size(), records[1].size());
  // The card lays where the new grid fits the buffers it has (the largest grid loaded so far) and
  // declines to the host where it outgrows them; the host's run lays every one on the host.
  std::size_t buffers = records[0].front().from.cells();  // the first grid's, loaded at the start
  int onDevice = 0;
  for (std::size_t i = 0; i < records[0].size(); ++i) {
    const RelayoutRecord &dev = records[0][i], &host = records[1][i];
    const bool fits = dev.to.cells() <= buffers;
    EXPECT_EQ(dev.onDevice, fits) << "re-layout " << i << " to " << dev.to.cells() << " cells, buffers "
                                  << buffers;
    if (dev.onDevice) {
      ++onDevice;
      EXPECT_EQ(dev.loadSeconds, 0.0);  // nothing loaded from the host
    } else {
      buffers = std::max(buffers, dev.to.cells());
    }
    EXPECT_FALSE(host.onDevice);
    EXPECT_GT(host.loadSeconds, 0.0);
    EXPECT_EQ(dev.reason, "halo");
    EXPECT_EQ(dev.step, host.step);
    EXPECT_EQ(dev.to, host.to);
  }
  EXPECT_GE(onDevice, 1) << "no re-layout ran on the card: the test shows nothing";
  EXPECT_SAME_STATE(states[0], states[1]);
}

}  // namespace
}  // namespace ngrid::gputest
