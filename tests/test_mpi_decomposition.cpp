// Layer ownership: slabs as equal as possible, halos, the errors for too many ranks, and slabs weighted
// by work (the cuts by measured work keep the run bit for bit; a heavy floor gets more even work).
#include <gtest/gtest.h>
#include <time.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>

#include "mpi/collective.hpp"
#include "mpi/slab_decomposition.hpp"
#include "src/commands.hpp"
#include "src/scene.hpp"
#include "src/work_window.hpp"
#include "src/simulation.hpp"
#include "test_mpi_util.hpp"

using namespace ngrid;

TEST(MpiDecomposition, SlabsAreAsEqualAsPossibleWithTheRemainderOnTheLastRanks) {
  const SlabDecomposition d({12, 10, 20}, 3, 4);
  EXPECT_EQ(d.ranks(), 3);
  EXPECT_EQ(d.owned(0), 6);
  EXPECT_EQ(d.owned(1), 7);
  EXPECT_EQ(d.owned(2), 7);
  EXPECT_EQ(d.begin(1), 6);
  EXPECT_EQ(d.end(2), 20);
  EXPECT_EQ(d.haloBelow(0), 0);
  EXPECT_EQ(d.haloAbove(0), 4);
  EXPECT_EQ(d.haloBelow(1), 4);
  EXPECT_EQ(d.haloAbove(2), 0);
  EXPECT_EQ(d.localDims(1), (GridDims{12, 10, 15}));
  EXPECT_EQ(d.localDims(2), (GridDims{12, 10, 11}));
  EXPECT_EQ(d.ownerOfLayer(5), 0);
  EXPECT_EQ(d.ownerOfLayer(6), 1);
  EXPECT_EQ(d.ownerOfLayer(19), 2);
  EXPECT_EQ(d.firstOwnedCell(2), std::size_t(13) * 120);
  for (int p = 1; p <= 5; ++p) {
    const SlabDecomposition e({3, 3, 20}, p, 4);
    int total = 0;
    for (int r = 0; r < p; ++r) {
      EXPECT_GE(e.owned(r), 4);
      EXPECT_LE(e.owned(r) - e.owned(0), 1);
      total += e.owned(r);
    }
    EXPECT_EQ(total, 20);
  }
}

TEST(MpiDecomposition, TooManyRanksNameTheLargestUsableCount) {
  EXPECT_EQ(SlabDecomposition::maxRanks(20, 4), 5);
  try {
    SlabDecomposition({10, 10, 20}, 6, 4);
    FAIL() << "6 slabs of 20 layers with rz 4 were accepted";
  } catch (const std::exception& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("at most 5 ranks"), std::string::npos) << m;
    EXPECT_NE(m.find("rz = 4"), std::string::npos) << m;
  }
  // One rank needs no halo: any depth.
  EXPECT_NO_THROW(SlabDecomposition({10, 10, 2}, 1, 4));
}

TEST(MpiDecomposition, ASimulationOnTooManyRanksFailsOnEveryRankWithTheReason) {
  const Comm c = test::world();
  if (c.size < 2) GTEST_SKIP() << "needs 2 or more ranks";
  // A fluid 4 P - 1 layers deep, with no floor on the layer count: one layer short for P slabs.
  const int layers = 4 * c.size - 1;
  Scene sc = defaultScene({"physics.model=mueller", "physics.spacing=0.025"});
  sc.fluid[0].max[2] = layers * sc.spacing;
  try {
    Simulation sim(sc, test::distributedOptions(c, 1));
    FAIL() << "accepted " << layers << " layers on " << c.size << " ranks";
  } catch (const CollectiveError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("run on at most " + std::to_string(c.size - 1) + " rank"), std::string::npos) << m;
  }
}

TEST(MpiDecomposition, TheComparatorOnSeveralRanksIsAClearError) {
  const Comm c = test::world();
  if (c.size < 2) GTEST_SKIP() << "needs 2 or more ranks";
  SimulationOptions o = test::distributedOptions(c, 0);
  o.neighbors = "uniform";
  try {
    Simulation sim(defaultScene({"physics.model=mueller", "physics.spacing=0.025"}), o);
    FAIL() << "the comparator ran on " << c.size << " ranks";
  } catch (const CollectiveError& e) {
    EXPECT_NE(std::string(e.what()).find("one rank only"), std::string::npos) << e.what();
  }
}

TEST(MpiDecomposition, TheNcclTransportIsAClearErrorHere) {
  const Comm c = test::world();
  SimulationOptions o = test::distributedOptions(c, 0);
  o.transport = "nccl";
  try {
    Simulation sim(defaultScene({"physics.model=mueller", "physics.spacing=0.025"}), o);
    FAIL() << "the NCCL transport was accepted";
  } catch (const std::exception& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("NCCL"), std::string::npos) << m;
    EXPECT_NE(m.find("--transport mpi"), std::string::npos) << m;
  }
}

TEST(MpiDecomposition, ActiveParticlesAddUpAndFillersSitOnTheLastRank) {
  const Comm c = test::world();
  // A floor of 21 layers shrinks the footprint to 11 x 9: 2,475 cells for 2,400 particles.
  Simulation sim(defaultScene({"physics.model=mueller", "physics.spacing=0.025"}), test::distributedOptions(c, 21));
  const std::vector<long long> active = sim.activeParticlesPerRank();
  ASSERT_EQ(int(active.size()), c.size);
  const SlabDecomposition& d = sim.decomposition();
  long long sum = 0;
  for (int r = 0; r < c.size; ++r) {
    sum += active[r];
    const long long cells = (long long)(d.layerCells() * std::size_t(d.owned(r)));
    if (r + 1 < c.size) EXPECT_EQ(active[r], cells) << "rank " << r;
    else EXPECT_GT(cells - active[r], 0) << "the fillers";
  }
  EXPECT_EQ(sum, (long long)sim.particles());
}

// ---- Slabs weighted by work (mpi/slab_decomposition.hpp balanced, src/simulation.cpp) ----

TEST(MpiDecomposition, BalancedCutsFollowTheWeightsAndKeepRzLayers) {
  const GridDims g{4, 4, 20};
  // Heavy top half: the cuts move up, every slab keeps its 4 layers.
  std::vector<double> w(20, 1.0);
  for (int k = 10; k < 20; ++k) w[k] = 3.0;
  const SlabDecomposition d = SlabDecomposition::balanced(g, 2, 4, w);
  EXPECT_EQ(d.begin(0), 0);
  EXPECT_EQ(d.end(1), 20);
  const std::vector<double> sums = d.slabSums(w);
  EXPECT_EQ(d.end(0), 13);  // 10 + 3 x 3 = 19 against 7 x 3 = 21: the nearest even split
  EXPECT_LT(imbalanceOf(sums), imbalanceOf(SlabDecomposition(g, 2, 4).slabSums(w)));
  // All the work in one layer: every other slab at its minimum, the loaded one as small as it may be.
  std::vector<double> spike(20, 0.0);
  spike[19] = 1.0;
  const SlabDecomposition e = SlabDecomposition::balanced(g, 3, 4, spike);
  for (int r = 0; r < 3; ++r) EXPECT_GE(e.owned(r), 4) << r;
  EXPECT_EQ(e.owned(2), 4);
  // No weight: equal layers; one rank: everything.
  EXPECT_EQ(SlabDecomposition::balanced(g, 3, 4, std::vector<double>(20, 0.0)).starts(),
            SlabDecomposition(g, 3, 4).starts());
  EXPECT_EQ(SlabDecomposition::balanced(g, 1, 4, w).owned(0), 20);
  // The depth check and its message stand; bad weights and bad cuts are refused.
  EXPECT_THROW(SlabDecomposition::balanced(g, 6, 4, w), std::runtime_error);
  EXPECT_THROW(SlabDecomposition::balanced(g, 2, 4, std::vector<double>(19, 1.0)), std::invalid_argument);
  std::vector<double> bad = w;
  bad[3] = -1;
  EXPECT_THROW(SlabDecomposition::balanced(g, 2, 4, bad), std::invalid_argument);
  EXPECT_THROW(SlabDecomposition(g, 4, std::vector<int>{0, 3, 20}), std::invalid_argument);
  EXPECT_THROW(SlabDecomposition(g, 4, std::vector<int>{0, 10, 19}), std::invalid_argument);
  EXPECT_EQ(SlabDecomposition(g, 4, std::vector<int>{0, 7, 20}).owned(1), 13);
  EXPECT_EQ(parseSlabBalance("work"), SlabBalance::Work);
  EXPECT_THROW(parseSlabBalance("cells"), std::invalid_argument);
}

namespace {

// A dam break whose water stands on a solid floor 20 cm thick across the whole tank: the bottom
// third of the grid is boundary particles, which cost about a quarter of a fluid particle each (they
// gather over the stencil but add only their fluid neighbours), under the water and the air with its
// void cells. The paper's radius-4 stencil keeps 3 ranks at rz = 4 and the test short.
Scene heavyFloorDam() {
  return parseScene(R"(
name = "heavy_floor"
[box]
min = [0.0, 0.0, 0.0]
max = [1.0, 0.25, 0.6]
[[solid]]
min = [0.0, 0.0, 0.0]
max = [1.0, 0.25, 0.2]
[[fluid]]
min = [0.0, 0.0, 0.2]
max = [0.3, 0.25, 0.5]
[physics]
spacing = 0.025
[stencil]
rx = 4
ry = 4
rz = 4
[run]
output_interval = 0.0
[output]
format = "none"
)",
                    "<heavy floor>", {});
}

double threadMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
}

// The work of each layer of a global state, measured apart from any run: the WCSPH interaction of
// that layer alone on a CPU backend of this process, its thread CPU time, the least of 15 repeats
// (interleaved over the layers, so that a slower spell of a shared core does not favour some layers).
std::vector<double> layerTimes(const Simulation& sim, const HostState& g) {
  auto b = makeNgridBackend(BackendKind::Cpu, 0);
  b->setParams(sim.params(), sim.stencil());
  b->load(g);
  std::vector<double> t(std::size_t(g.dims.nz), 0.0);
  for (int rep = 0; rep < 15; ++rep)
    for (int k = 0; k < g.dims.nz; ++k) {
      const double t0 = threadMs();
      b->interact(k, k + 1);
      const double ms = threadMs() - t0;
      if (rep == 0 || ms < t[k]) t[k] = ms;
    }
  b->takeMaxima();
  return t;
}

// Rank 0 runs measure() while the other ranks wait without spinning (a barrier polled between
// sleeps), so that where the ranks share cores (CI: 3 ranks on 2) the measured layers are not
// slowed by ranks busy-waiting in a collective. Collective; the times on rank 0.
std::vector<double> measuredOnRootAlone(const Comm& c, const std::function<std::vector<double>()>& measure) {
  std::vector<double> t;
  if (c.root()) t = measure();
  MPI_Request r;
  MPI_Ibarrier(c.comm, &r);
  for (int done = 0;;) {
    MPI_Test(&r, &done, MPI_STATUS_IGNORE);
    if (done) break;
    usleep(2000);
  }
  return t;
}

SimulationOptions balanced(const Comm& c, const std::string& mode) {
  SimulationOptions o = test::distributedOptions(c, 12);
  o.balance = mode;
  o.balanceEvery = 0;  // the cuts of the set-up alone, unless a test moves them
  return o;
}

}  // namespace

TEST(MpiBalance, AHeavyFloorGetsSlabsOfMoreEvenWorkThanParticleBalancedSlabs) {
  const Comm c = test::world();
  if (c.size < 2) GTEST_SKIP() << "needs 2 or more ranks";
  const Scene sc = heavyFloorDam();
  Simulation byParticles(sc, balanced(c, "particles"));
  Simulation byWork(sc, balanced(c, "work"));
  Simulation byLayers(sc, balanced(c, "layers"));
  ASSERT_EQ(byParticles.dims(), byWork.dims());
  const HostState g = byParticles.fetch();
  std::vector<double> t = measuredOnRootAlone(c, [&] { return layerTimes(byParticles, g); });
  const std::size_t nz = std::size_t(byWork.dims().nz);
  t.resize(nz);
  MPI_Bcast(t.data(), int(nz), MPI_DOUBLE, 0, c.comm);
  const double particles = imbalanceOf(byParticles.decomposition().slabSums(t));
  const double work = imbalanceOf(byWork.decomposition().slabSums(t));
  const double layers = imbalanceOf(byLayers.decomposition().slabSums(t));
  // Particle-balanced slabs give the floor's rank too little work; the cost model's do better.
  // Measured: 1.15 (CI, 2 cores busy) to 1.23 (an idle machine) by particles, 1.03 to 1.09 by work.
  EXPECT_GT(particles, 1.1) << "the scene is not uneven enough to tell";
  EXPECT_LT(work, particles);
  EXPECT_LT(work, 1.2);  // layers of about 6% of a slab each at 3 ranks: the granularity
  RecordProperty("imbalance_layers", std::to_string(layers));
  RecordProperty("imbalance_particles", std::to_string(particles));
  RecordProperty("imbalance_work", std::to_string(work));
  if (c.root())
    std::printf("[ balance  ] %d ranks: measured work imbalance (max / mean) %.3f by layers (%s), %.3f by particles "
                "(%s), %.3f by work (%s)\n",
                c.size, layers, byLayers.decomposition().describe().c_str(), particles,
                byParticles.decomposition().describe().c_str(), work, byWork.decomposition().describe().c_str());
}

TEST(MpiBalance, MeasuredPiecesOfLayersGiveCutsOfMoreEvenWork) {
  // What the ranks report: the time of each piece of layers they computed (here the layers' own
  // times, in pieces of 3 as a rank's chunks come), spread back over the layers by the cost model,
  // then cut. Measured on this process alone, so that the ranks' cores, which may differ in speed on
  // a shared machine (a difference the running balance rightly follows), do not enter.
  const Comm c = test::world();
  if (c.size < 2) GTEST_SKIP() << "needs 2 or more ranks";
  const Scene sc = heavyFloorDam();
  Simulation byParticles(sc, balanced(c, "particles"));
  const HostState g = byParticles.fetch();
  const std::vector<double> t = measuredOnRootAlone(c, [&] { return layerTimes(byParticles, g); });
  if (!c.root()) return;
  std::vector<WorkPiece> pieces;
  for (int k = 0; k < g.dims.nz; k += 3) {
    WorkPiece w{k, std::min(g.dims.nz, k + 3), 0.0};
    for (int q = w.k0; q < w.k1; ++q) w.ms += t[q];
    pieces.push_back(w);
  }
  const std::vector<double> spread = spreadWork(censusOfLayers(g), CellCosts{}, pieces);
  double total = 0, spreadTotal = 0;
  for (int k = 0; k < g.dims.nz; ++k) {
    total += t[k];
    spreadTotal += spread[k];
  }
  EXPECT_NEAR(spreadTotal, total, 1e-9 * total);  // every measured millisecond lands on a layer
  const SlabDecomposition cuts = SlabDecomposition::balanced(g.dims, c.size, 4, spread);
  for (int r = 0; r < c.size; ++r) EXPECT_GE(cuts.owned(r), 4);
  const double measured = imbalanceOf(cuts.slabSums(t));
  const double particles = imbalanceOf(byParticles.decomposition().slabSums(t));
  EXPECT_LT(measured, particles);
  EXPECT_LT(measured, 1.2);
  std::printf("[ balance  ] %d ranks: cuts from measured pieces %.3f (%s), particle-balanced %.3f\n", c.size, measured,
              cuts.describe().c_str(), particles);
}

TEST(MpiBalance, WorkWindowSumsEveryRanksPiecesOnRankZero) {
  // Rank r measures (r + 1) ms on layers [0, 4) and 1 ms on [4, 8), twice: rank 0 merges the pieces
  // by range, every rank sees the ranks' max over mean; a reset starts a new window, the total stays.
  const Comm c = test::world();
  WorkWindow w;
  const double mine = double(c.rank + 1);
  for (int i = 0; i < 2; ++i) w.add(c, {{0, 4, mine}, {4, 8, 1.0}});
  EXPECT_DOUBLE_EQ(w.totalMs(), 2 * (mine + 1.0));
  double mean = 0, most = 0;
  for (int r = 0; r < c.size; ++r) {
    mean += 2.0 * (r + 2) / c.size;
    most = std::max(most, 2.0 * (r + 2));
  }
  EXPECT_DOUBLE_EQ(w.imbalance(), most / mean);
  if (c.root()) {
    ASSERT_EQ(w.pieces().size(), 2u);
    double first = 0;
    for (int r = 0; r < c.size; ++r) first += 2.0 * (r + 1);
    EXPECT_EQ(w.pieces()[0].k0, 0);
    EXPECT_EQ(w.pieces()[0].k1, 4);
    EXPECT_DOUBLE_EQ(w.pieces()[0].ms, first);
    EXPECT_DOUBLE_EQ(w.pieces()[1].ms, 2.0 * c.size);
  } else {
    EXPECT_TRUE(w.pieces().empty());
  }
  w.reset(c.size);
  EXPECT_EQ(w.imbalance(), 0.0);
  EXPECT_TRUE(w.pieces().empty());
  EXPECT_DOUBLE_EQ(w.totalMs(), 2 * (mine + 1.0));
}

TEST(MpiBalance, CutsMovedToTheMeasuredWorkKeepTheRunBitIdentical) {
  // Cuts by work at set-up, the periodic check every 20 steps, then a move forced at step 30 on the
  // work measured since (whatever the machine's noise makes of it), and the run goes on: the state
  // is the one-rank state.
  const Comm c = test::world();
  const Scene sc = heavyFloorDam();
  // Measured work moves the cuts in work mode only: a particles run keeps its cuts.
  Simulation fixed(sc, balanced(c, "particles"));
  for (int i = 0; i < 10; ++i) fixed.advance();
  EXPECT_FALSE(fixed.rebalance(true));
  SimulationOptions w = balanced(c, "work");
  w.balanceEvery = 20;
  Simulation run(sc, w);
  for (int i = 0; i < 30; ++i) run.advance();
  const bool moved = run.rebalance(true);
  ASSERT_FALSE(run.rebalances().empty());
  EXPECT_EQ(run.rebalances().front().reason, "start");
  if (c.size > 1) {
    // A move opens a new measurement window; the one it was measured on is in its record.
    EXPECT_GT(moved ? run.rebalances().back().imbalanceMeasured : run.lastMeasuredImbalance(), 0.0);
    for (const RebalanceRecord& b : run.rebalances()) {
      int layers = 0;
      for (int n : b.layers) {
        EXPECT_GE(n, 4);
        layers += n;
      }
      EXPECT_EQ(layers, run.dims().nz);
    }
  } else {
    EXPECT_FALSE(moved);
  }
  for (int i = 0; i < 30; ++i) run.advance();
  const HostState distributed = run.fetch();
  if (!c.root()) return;
  Simulation ref(sc, test::referenceOptions(12));
  for (int i = 0; i < 60; ++i) ref.advance();
  EXPECT_TRUE(test::sameState(distributed, ref.fetch()));
}

TEST(MpiBalance, TheSummaryRecordsTheModeTheCutsAndTheMeasuredWork) {
  const Comm c = test::world();
  RunArgs a;
  a.out = (std::filesystem::temp_directory_path() / ("ngrid_mpi_test_balance_" + std::to_string(c.size))).string();
  if (c.root()) std::filesystem::remove_all(a.out);
  MPI_Barrier(c.comm);
  a.backend = "cpu";
  a.quiet = true;
  a.steps = 12;
  a.balance = "particles";
  a.balanceEvery = 5;
  a.sets = {"physics.spacing=0.025", "stencil.rx=4", "stencil.ry=4", "stencil.rz=4", "output.format=\"none\""};
  ASSERT_EQ(runCommand(a, c, "ngrid run --balance particles --balance-every 5"), 0);
  if (!c.root()) return;
  std::ifstream in(a.out + "/summary.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  const auto& b = j["distribution"]["balance"];
  EXPECT_EQ(b["mode"], "particles");
  EXPECT_EQ(b["check_every_steps"], 5);
  EXPECT_EQ(b["cell_costs"]["fluid"], 1.0);
  EXPECT_LT(b["cell_costs"]["boundary"].get<double>(), 1.0);
  ASSERT_EQ(b["work_ms_per_step_per_rank"].size(), std::size_t(c.size));
  for (const auto& w : b["work_ms_per_step_per_rank"]) EXPECT_GT(w.get<double>(), 0.0);
  EXPECT_GE(b["work_imbalance"].get<double>(), 1.0);
  // The set-up's placement of the cuts, as many layers as the grid has; particles mode never moves them.
  ASSERT_EQ(b["placements"].size(), 1u);
  EXPECT_EQ(b["placements"][0]["reason"], "start");
  EXPECT_EQ(b["placements"][0]["weights"], "particles");
  int layers = 0;
  for (const auto& n : b["placements"][0]["layers_per_rank"]) layers += n.get<int>();
  EXPECT_EQ(layers, j["grid"]["dims"][2].get<int>());
  EXPECT_EQ(b["placements"][0]["layers_per_rank"], j["distribution"]["layers_per_rank"]);
}
