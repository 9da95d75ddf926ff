// Fluid particles whose density leaves [physics.density_out_min, _max] are excluded from the run
// (kernels/excluded.hpp, DualSPHysics' RhopOut): they stop at once, keep their ids and their last
// state through re-layouts, threads and restarts, and the rest of the run goes on.
#include <gtest/gtest.h>
#include <omp.h>

#include <cstring>
#include <filesystem>
#include <map>

#include "io/checkpoint.hpp"
#include "kernels/excluded.hpp"
#include "kernels/symplectic_math.hpp"
#include "kernels/wcsph_cell.hpp"
#include "src/commands.hpp"
#include "src/simulation.hpp"
#include "test_state.hpp"

using namespace ngrid;

namespace {

// The default dam break, coarse, with a range so narrow that its collapsing column excludes a few
// particles from step 40 on (10 by step 104: densities near 1,003 kg/m^3 at the foot of the column).
const std::vector<std::string> kSets = {"physics.spacing=0.025", "physics.density_out_min=997",
                                        "physics.density_out_max=1003", "stencil.rx=4", "stencil.ry=4",
                                        "stencil.rz=4"};

struct Held {
  std::map<std::uint32_t, std::pair<Vec4, Vec4>> excluded;  // particle id -> (position, velocity)
  std::size_t particles = 0;                                 // cells holding a particle
  bool eachOnce = true;
};

Held census(const HostState& s) {
  Held h;
  std::vector<char> seen(s.nReal, 0);
  for (std::size_t c = 0; c < s.size(); ++c) {
    if (!holdsParticle(s.id[c], s.nReal)) continue;
    ++h.particles;
    const std::uint32_t id = idOf(s.id[c]);
    if (seen[id]++) h.eachOnce = false;
    if (isExcluded(s.id[c])) h.excluded[id] = {s.posp[c], s.veld[c]};
  }
  return h;
}

bool sameVec(const Vec4& a, const Vec4& b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST(DensityOut, IntegrateCellExcludesOnlyFluidLeavingTheRange) {
  SphParams p;
  p.nReal = 3;
  p.nFluid = 2;
  p.rho0 = 1000;
  p.invRho0 = 1e-3f;
  p.taitB = 1e5f;
  p.rhoOutMin = 700;
  p.rhoOutMax = 1300;
  Vec4 posp[4] = {{0, 0, 0, 0}, {1, 0, 0, 0}, {2, 0, 0, 0}, {3, 0, 0, 0}};
  Vec4 veld[4] = {{0, 0, 0, 1000}, {0, 0, 0, 1000}, {0, 0, 0, 1000}, {0, 0, 0, 1000}};
  Vec4 prev[4] = {veld[0], veld[1], veld[2], veld[3]};
  const std::uint32_t wall = makeCode(ParticleKind::Boundary, 2);
  std::uint32_t id[4] = {0, 1, wall, 3};  // fluid, fluid, boundary, filler
  // Density rates: cell 0 stays in range, cell 1 leaves it (1000 + 1 s x 400 > 1300), the boundary
  // particle would too.
  const Vec4 res[4] = {{0, 0, 0, 100}, {1, 0, 0, 400}, {0, 0, 0, 400}, {0, 0, 0, 400}};
  VerletStep step;
  step.dt = 1.0f;
  step.dtHalf2 = 0.5f;
  step.dtRate = 1.0f;
  step.euler = 1;
  StateView s{posp, veld, id, prev};
  for (std::size_t c = 0; c < 4; ++c) EXPECT_TRUE(integrateCell(s, res, c, step, p)) << c;
  EXPECT_EQ(id[0], 0u);
  EXPECT_EQ(veld[0].w, 1100.0f);
  EXPECT_EQ(id[1], excludedCode(1u)) << "a fluid particle at 1400 kg/m^3 is excluded";
  EXPECT_TRUE(sameVec(posp[1], Vec4{1, 0, 0, 0})) << "and keeps the state it had";
  EXPECT_EQ(veld[1].w, 1000.0f);
  EXPECT_EQ(id[2], wall) << "a boundary particle is never excluded";
  EXPECT_EQ(id[3], 3u);
  // Excluded, it is a filler to the physics: the next step leaves it as it is.
  EXPECT_TRUE(isFiller(id[1], p));
  EXPECT_TRUE(integrateCell(s, res, 1, step, p));
  EXPECT_TRUE(sameVec(posp[1], Vec4{1, 0, 0, 0}));
  // Off (the default): nothing is excluded, whatever the density.
  p.rhoOutMin = p.rhoOutMax = 0;
  id[0] = 0;
  veld[0].w = 5000;
  prev[0] = veld[0];
  EXPECT_TRUE(integrateCell(s, res, 0, step, p));
  EXPECT_EQ(id[0], 0u);
}

TEST(DensityOut, TheSymplecticCorrectorExcludesToo) {
  SphParams p;
  p.nReal = 1;
  p.nFluid = 1;
  p.rho0 = 1000;
  p.invRho0 = 1e-3f;
  p.taitB = 1e5f;
  p.rhoOutMin = 700;
  p.rhoOutMax = 1300;
  Vec4 posp[1] = {{0, 0, 0, 0}}, veld[1] = {{0, 0, 0, 1000}}, prev[1] = {{0, 0, 0, 0}};
  std::uint32_t id[1] = {0};
  const Vec4 res[1] = {{0, 0, 0, 800}};  // a density rate that takes it past 1300 within the step
  StateView s{posp, veld, id, prev};
  SymplecticStage st;
  st.dt = 1.0f;
  st.dtHalf = 0.5f;
  st.part = kSymplecticPredictor;
  EXPECT_TRUE(symplecticCell(s, res, 0, st, p));
  EXPECT_EQ(id[0], 0u) << "the predictor (1400 at the half step) does not exclude: DualSPHysics tests the corrector";
  const Vec4 half = veld[0];
  st.part = kSymplecticCorrector;
  EXPECT_TRUE(symplecticCell(s, res, 0, st, p));
  EXPECT_EQ(id[0], excludedCode(0u)) << "the corrected density leaves [700, 1300]";
  EXPECT_EQ(std::memcmp(&veld[0], &half, sizeof half), 0) << "and the particle keeps its state";
}

TEST(DensityOut, ExcludedParticlesStayPutThroughStepsARelayoutAndThreads) {
  const Scene sc = defaultScene(kSets);
  HostState last[2];
  for (int t = 0; t < 2; ++t) {
    omp_set_num_threads(t + 1);
    SimulationOptions o;
    o.backend = "cpu";
    Simulation sim(sc, o);
    for (int i = 0; i < 100; ++i) sim.advance();
    const Held a = census(sim.fetch());
    ASSERT_GT(a.excluded.size(), 0u) << "the scene must exclude particles for this test to mean anything";
    EXPECT_EQ(a.particles, std::size_t(sim.particles()));
    EXPECT_TRUE(a.eachOnce);
    for (int i = 0; i < 30; ++i) sim.advance();
    ASSERT_TRUE(sim.relayout("test", -1.0)) << "the forced re-layout ran";
    const Held b = census(sim.fetch());
    EXPECT_EQ(b.particles, std::size_t(sim.particles())) << "a re-layout keeps every particle, excluded ones too";
    EXPECT_TRUE(b.eachOnce);
    EXPECT_GE(b.excluded.size(), a.excluded.size());
    for (const auto& [id, st] : a.excluded) {
      const auto it = b.excluded.find(id);
      ASSERT_NE(it, b.excluded.end()) << "particle " << id << " is excluded for good";
      EXPECT_TRUE(sameVec(it->second.first, st.first) && sameVec(it->second.second, st.second))
          << "particle " << id << " moved after its exclusion";
    }
    for (int i = 0; i < 20; ++i) sim.advance();  // and the run goes on after the re-layout
    last[t] = sim.fetch();
  }
  omp_set_num_threads(2);
  EXPECT_TRUE(test::sameState(last[0], last[1])) << "1 and 2 threads, with exclusions";
}

#if NGRID_HAVE_HDF5
TEST(DensityOut, RestartWithExcludedParticlesReproducesTheUninterruptedRun) {
  const auto dir = [](const char* n) {
    const std::string d = std::filesystem::temp_directory_path() / (std::string("ngrid_test_dout_") + n);
    std::filesystem::remove_all(d);
    return d;
  };
  const std::string whole = dir("whole"), first = dir("first"), second = dir("second");
  RunArgs a;
  a.backend = "cpu";
  a.quiet = true;
  a.sets = kSets;
  a.sets.push_back("run.output_interval=0.01");
  a.out = whole;
  a.steps = 130;
  ASSERT_EQ(runCommand(a, Comm::world(), "whole"), 0);
  a.out = first;
  a.steps = 100;
  ASSERT_EQ(runCommand(a, Comm::world(), "first"), 0);
  a.out = second;
  a.steps = 130;
  a.restart = first + "/checkpoint.h5";
  ASSERT_EQ(runCommand(a, Comm::world(), "second"), 0);
  const io::CheckpointData f = io::readCheckpoint(first + "/checkpoint.h5", Comm::world());
  ASSERT_GT(census(f.state).excluded.size(), 0u) << "the checkpoint must hold excluded particles";
  const io::CheckpointData x = io::readCheckpoint(whole + "/checkpoint.h5", Comm::world());
  const io::CheckpointData y = io::readCheckpoint(second + "/checkpoint.h5", Comm::world());
  EXPECT_EQ(x.step, 130);
  EXPECT_EQ(y.step, 130);
  EXPECT_TRUE(test::sameState(x.state, y.state));
  EXPECT_EQ(x.time, y.time);
}
#endif
