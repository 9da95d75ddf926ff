// Decomposition invariance: a run on P ranks (the rank count of this test process) gives the state
// of the same run on one rank, bit for bit, through re-layouts, shape checks and recall measures.
#include <gtest/gtest.h>

#include <algorithm>

#include "src/ngrid_solver.hpp"
#include "src/scene.hpp"
#include "src/simulation.hpp"
#include "test_mpi_util.hpp"

using namespace ngrid;

namespace {

// The default dam break, coarser: 12 x 10 x 20 fluid particles, 2,400 (with the WCSPH model, and its
// walls of boundary particles, on the paper's radius-4 stencil, which keeps the slabs of 3 ranks
// at rz = 4 layers and the test short: the invariance does not depend on the stencil).
// `model` is "mueller", "wcsph" or "symplectic" (wcsph with physics.integrator = "symplectic"),
// optionally with the search after a colon ("wcsph:grid"); the paper's stencil by default, whose
// re-layouts and recall these tests also follow.
Scene smallDam(std::string model, std::vector<std::string> sets = {}) {
  std::string search = "stencil";
  if (const auto colon = model.find(':'); colon != std::string::npos) {
    search = model.substr(colon + 1);
    model = model.substr(0, colon);
  }
  if (model == "symplectic") {
    model = "wcsph";
    sets.push_back("physics.integrator=symplectic");
  }
  sets.insert(sets.begin(), "run.neighbors=" + search);
  sets.push_back("physics.spacing=0.025");
  sets.push_back("physics.model=" + model);
  if (model == "wcsph")
    for (const char* k : {"stencil.rx=4", "stencil.ry=4", "stencil.rz=4"}) sets.push_back(k);
  return defaultScene(sets);
}
Scene smallDefaultDam(std::vector<std::string> sets = {}) { return smallDam("mueller", sets); }

// Steps of a test run: WCSPH steps cost more; 120 cross three Euler steps of its Verlet; a
// symplectic step is two interactions.
long stepsFor(const std::string& model, long mueller) {
  if (model.rfind("symplectic", 0) == 0) return std::min(mueller, 60L);
  return model.rfind("wcsph", 0) == 0 ? std::min(mueller, 120L) : mueller;
}

class BothModels : public ::testing::TestWithParam<std::string> {};

// Layers enough for 3 ranks, whatever this run's rank count: the reference and every rank count
// then lay the same grids.
constexpr int kMinLayers = 12;

}  // namespace

TEST_P(BothModels, DamBreakOnPRanksEqualsOneRankBitForBit) {
  const Comm c = test::world();
  const Scene sc = smallDam(GetParam(), {"grid.relayout_check_every=5"});
  const long steps = stepsFor(GetParam(), 300);
  HostState distributed;
  std::vector<RelayoutRecord> relayouts;
  {
    Simulation sim(sc, test::distributedOptions(c, kMinLayers));
    ASSERT_NE(sim.ngridSolver(), nullptr);
    for (long i = 0; i < steps; ++i) sim.advance();
    distributed = sim.fetch();
    relayouts = sim.relayouts();
  }
  if (!c.root()) return;
  Simulation ref(sc, test::referenceOptions(kMinLayers));
  for (long i = 0; i < steps; ++i) ref.advance();
  EXPECT_TRUE(test::sameState(distributed, ref.fetch()));
  // The shape checks ran (and decided alike) on both.
  ASSERT_EQ(relayouts.size(), ref.relayouts().size());
  for (std::size_t i = 0; i < relayouts.size(); ++i) {
    EXPECT_EQ(relayouts[i].step, ref.relayouts()[i].step);
    EXPECT_EQ(relayouts[i].accepted, ref.relayouts()[i].accepted);
    EXPECT_EQ(relayouts[i].recallAfter, ref.relayouts()[i].recallAfter);
  }
}

TEST(MpiInvariance, ACollectiveRelayoutKeepsTheRunBitIdentical) {
  const Comm c = test::world();
  const Scene sc = smallDefaultDam({"grid.relayout_check_every=0"});
  // Step 160: a re-layout forced through (recall before 0: the best candidate always wins), new
  // dimensions, the layers dealt to the ranks again; then recall measured collectively.
  auto run = [&](Simulation& sim, std::vector<HostState>* marks) {
    for (int i = 0; i < 160; ++i) sim.advance();
    if (marks) marks->push_back(sim.fetch());
    EXPECT_TRUE(sim.relayout("test", 0.0));
    if (marks) marks->push_back(sim.fetch());
    for (int i = 0; i < 40; ++i) sim.advance();
    const RecallStats r = sim.recall();
    EXPECT_GT(r.recall, 0.9);
    if (marks) marks->push_back(sim.fetch());
    return r;
  };
  std::vector<HostState> marks;
  Simulation sim(sc, test::distributedOptions(c, kMinLayers));
  const GridDims before = sim.dims();
  const RecallStats r = run(sim, &marks);
  EXPECT_NE(sim.dims(), before);
  EXPECT_GE(sim.dims().nz, kMinLayers);
  EXPECT_EQ(sim.decomposition().global(), sim.dims());
  // Every rank holds its share of the new grid, and the shares add up.
  const std::vector<long long> active = sim.activeParticlesPerRank();
  long long sum = 0;
  for (long long n : active) sum += n;
  EXPECT_EQ(sum, (long long)sim.particles());
  if (!c.root()) return;
  Simulation ref(sc, test::referenceOptions(kMinLayers));
  std::vector<HostState> refMarks;
  const RecallStats rr = run(ref, &refMarks);
  ASSERT_EQ(marks.size(), refMarks.size());
  for (std::size_t i = 0; i < marks.size(); ++i) EXPECT_TRUE(test::sameState(marks[i], refMarks[i])) << "mark " << i;
  EXPECT_EQ(r.found, rr.found);
  EXPECT_EQ(r.truth, rr.truth);
  EXPECT_EQ(sim.relayouts().back().method, ref.relayouts().back().method);
}

TEST_P(BothModels, AStirredFluidWhoseParticlesCrossSlabsStaysBitIdentical) {
  // Positions jittered in z and velocities stirred (as in the Z-sort test): particles overtake each
  // other across slab boundaries every few steps, so the merges run (carrying the WCSPH Verlet
  // memory with the particles); the state goes in by restore().
  const Comm c = test::world();
  const Scene sc = smallDam(GetParam(), {"grid.relayout_check_every=0"});
  const int steps = int(stepsFor(GetParam(), 80));
  Simulation sim(sc, test::distributedOptions(c, kMinLayers));
  test::stir(sim, sc.spacing);
  for (int i = 0; i < steps; ++i) sim.advance();
  const HostState distributed = sim.fetch();
  const long long rounds = sim.ngridSolver()->takeCounters().zsort.rounds;
  if (c.size > 1) EXPECT_GT(rounds, 0);
  if (!c.root()) return;
  Simulation ref(sc, test::referenceOptions(kMinLayers));
  test::stir(ref, sc.spacing);
  for (int i = 0; i < steps; ++i) ref.advance();
  EXPECT_TRUE(test::sameState(distributed, ref.fetch()));
}

TEST(MpiInvariance, ExcludedParticlesOnPRanksEqualOneRankBitForBit) {
  // physics.density_out_min / _max (kernels/excluded.hpp), so narrow that the collapsing column
  // excludes particles from step 40 on: an excluded particle's marked id travels in the halo and
  // across slab cuts, and the run on P ranks stays the run on one.
  const Comm c = test::world();
  const Scene sc = smallDam("wcsph:grid", {"physics.density_out_min=997", "physics.density_out_max=1003"});
  const int steps = 120;
  HostState distributed;
  {
    Simulation sim(sc, test::distributedOptions(c, kMinLayers));
    for (int i = 0; i < steps; ++i) sim.advance();
    distributed = sim.fetch();
  }
  if (!c.root()) return;
  long long excluded = 0;
  for (std::uint32_t id : distributed.id) excluded += (id & 0x80000000u) != 0;
  EXPECT_GT(excluded, 0) << "the scene must exclude particles for this test to mean anything";
  Simulation ref(sc, test::referenceOptions(kMinLayers));
  for (int i = 0; i < steps; ++i) ref.advance();
  EXPECT_TRUE(test::sameState(distributed, ref.fetch()));
}

TEST_P(BothModels, OverlapChangesNothing) {
  // Interior layers computed while the halo messages fly, or every layer after them: the same state.
  const Comm c = test::world();
  const Scene sc = smallDam(GetParam());
  HostState states[2];
  for (int overlap = 0; overlap < 2; ++overlap) {
    SimulationOptions o = test::distributedOptions(c, kMinLayers);
    o.overlap = overlap == 1;
    o.interiorChunks = 3;
    Simulation sim(sc, o);
    for (int i = 0; i < 30; ++i) sim.advance();
    states[overlap] = sim.fetch();
  }
  if (c.root()) EXPECT_TRUE(test::sameState(states[0], states[1]));
}

TEST(MpiInvariance, OneRankIsThePlainStepOnTheBackend) {
  // On this process alone the ngrid solver is one slab with no neighbours: its step is the three
  // line sorts, density and forces over the whole grid, called straight on a backend here.
  const Scene sc = smallDefaultDam({"grid.relayout_check_every=0"});
  Simulation sim(sc, test::referenceOptions(0));
  HostState ref = sim.fetch();
  auto b = makeNgridBackend(BackendKind::Cpu, 0);
  b->setParams(sim.params(), sim.stencil());
  b->load(ref);
  const int nz = ref.dims.nz;
  for (int i = 0; i < 30; ++i) {
    sim.advance();
    for (int axis = 0; axis < 3; ++axis) b->sortLines(axis, 0, nz);
    b->density(0, nz);
    b->forces(0, nz);
  }
  b->fetch(ref);
  EXPECT_TRUE(test::sameState(sim.fetch(), ref));
  // And the comparison can fail: one more plain step moves the particles.
  for (int axis = 0; axis < 3; ++axis) b->sortLines(axis, 0, nz);
  b->density(0, nz);
  b->forces(0, nz);
  b->fetch(ref);
  EXPECT_FALSE(test::sameState(sim.fetch(), ref));
}

TEST(MpiInvariance, TheDefaultLayerFloorIsRanksTimesRz) {
  const Comm c = test::world();
  SimulationOptions o;
  o.backend = "cpu";
  o.comm = c;
  Simulation sim(smallDefaultDam(), o);
  EXPECT_EQ(sim.minLayers(), c.size > 1 ? c.size * 4 : 1);
  ASSERT_NE(sim.ngridSolver(), nullptr);
  EXPECT_EQ(sim.ngridSolver()->layout().ranks(), c.size);
}

TEST(MpiInvariance, TheExactGridDeepensAShallowHaloAndStaysBitIdentical) {
  // Mueller (h = 2 spacings) with a halo of one layer: on several ranks the particles a layer away
  // across a slab boundary are within the support, so the exact grid deepens the halo; the state
  // stays the one-rank state bit for bit.
  const Comm c = test::world();
  const Scene sc = smallDam("mueller:grid", {"stencil.rx=1", "stencil.ry=1", "stencil.rz=1"});
  // The grid is also re-laid whenever some cut would need a halo deeper than rz (here 1): at the
  // same steps on every rank count (src/simulation.cpp checkHaloSpread).
  Simulation sim(sc, test::distributedOptions(c, kMinLayers));
  for (int i = 0; i < 60; ++i) sim.advance();
  const HostState distributed = sim.fetch();
  const std::vector<RelayoutRecord> relayouts = sim.relayouts();
  // (A re-lay starts from the scene's halo again, which the next step deepens: the deepenings count.)
  if (c.size > 1) EXPECT_GT(sim.ngridSolver()->haloDeepenings(), 0);
  if (!c.root()) return;
  Simulation ref(sc, test::referenceOptions(kMinLayers));
  for (int i = 0; i < 60; ++i) ref.advance();
  EXPECT_TRUE(test::sameState(distributed, ref.fetch()));
  ASSERT_FALSE(relayouts.empty());
  ASSERT_EQ(relayouts.size(), ref.relayouts().size());
  for (std::size_t i = 0; i < relayouts.size(); ++i) {
    EXPECT_EQ(relayouts[i].reason, "halo");
    EXPECT_EQ(relayouts[i].step, ref.relayouts()[i].step);
    EXPECT_EQ(relayouts[i].to, ref.relayouts()[i].to);
  }
}

INSTANTIATE_TEST_SUITE_P(MpiInvariance, BothModels,
                         ::testing::Values(std::string("mueller"), std::string("wcsph"), std::string("mueller:grid"),
                                           std::string("wcsph:grid"), std::string("symplectic"),
                                           std::string("symplectic:grid")),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (char& ch : n)
                             if (ch == ':') ch = '_';
                           return n;
                         });
