// The exact neighbourhood grid (run.neighbors = "grid") on the GPU against the CPU backend: the
// default dam break at dp = 0.025 m (Wendland, three wall layers) and DualSPHysics' dam break at
// dp = 0.02 m (the cubic spline, one-layer walls, a column), from a start with the fluid jittered by up
// to 0.2 dp, so that the passes sort for real and the brick boxes are ragged.
//
// Reproducible build: the state (Verlet memory included), every time step and the simulated time
// after 45 steps (an Euler step at 40) bit for bit, with every kernel (gpu.gather "tiled", "tiled1",
// "tiled4": the warp queues of two sizes, warps of a row or of 4 rows; "direct": a thread per cell;
// gpu.exact_kernel "flat": the flattened warp queues of "tiled"),
// with bricks split (grid.brick_extent 0) too, and Mueller's two gathers. Fast build: one step within the comparator's tolerance, positions matched by id.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "gpu_test_util.hpp"
#include "src/scene.hpp"
#include "src/ngrid_solver.hpp"
#include "src/simulation.hpp"

namespace ngrid::gputest {
namespace {

const char* kDsph = NGRID_TEST_SCENES "/dsph_dambreak.toml";

Scene sceneOf(bool dsph, const std::vector<std::string>& sets) {
  std::vector<std::string> all = sets;
  if (dsph) {
    all.insert(all.begin(), "physics.spacing=0.02");
    return loadSceneFile(kDsph, all);
  }
  all.insert(all.begin(), "physics.spacing=0.025");
  return defaultScene(all);
}

Simulation gridSim(const std::string& backend, bool dsph, const std::vector<std::string>& sets = {}) {
  SimulationOptions o;
  o.backend = backend;
  o.neighbors = "grid";
  return Simulation(sceneOf(dsph, sets), o);
}

HostState jittered(Simulation& sim) { return jitteredFluid(sim.fetch(), sim.scene().spacing, 11); }

struct Trace {
  std::vector<double> dts, times;
  std::map<int, HostState> states;
};

Trace runSteps(Simulation& sim, const HostState& start, int n, const std::vector<int>& kept) {
  sim.restore(RunPoint{}, start);
  Trace t;
  for (int step = 1; step <= n; ++step) {
    sim.advance();
    t.dts.push_back(sim.timeSteps().last);
    t.times.push_back(sim.time());
    for (int k : kept)
      if (k == step) t.states[step] = sim.fetch();
  }
  return t;
}

void expectSameRun(const Trace& cpu, const Trace& gpu) {
  ASSERT_EQ(cpu.dts.size(), gpu.dts.size());
  for (std::size_t i = 0; i < cpu.dts.size(); ++i) {
    ASSERT_EQ(cpu.dts[i], gpu.dts[i]) << "the time step of step " << i + 1 << " differs";
    ASSERT_EQ(cpu.times[i], gpu.times[i]) << "step " << i + 1;
  }
  for (const auto& [step, s] : cpu.states) {
    SCOPED_TRACE("step " + std::to_string(step));
    ASSERT_EQ(s.dims, gpu.states.at(step).dims);
    EXPECT_SAME_STATE(s, gpu.states.at(step));
  }
}

TEST_F(GpuTest, ReproducibleExactGridEqualsCpuForNSteps) {
  SKIP_UNLESS_REPRODUCIBLE("the bit-equal exact-grid state after N steps");
  const int N = 45;
  const std::vector<int> kept = {1, 2, 20, 39, 40, 41, N};
  for (bool dsph : {false, true})
    for (const char* extent : {"grid.brick_extent=[10, 3, 4]", "grid.brick_extent=[0, 0, 0]"})
      // The pair list at the default skin; at a thin one, built every few steps (the CUDA build's
      // one-pass fill into the last build's widths); and none (the search every step). The list in
      // the search's order (the default) and with its close candidates first (ListWriter's moves).
      for (const std::string skin : {"", "grid.list_skin=0.003", "grid.list_skin=0"})
      for (const std::string order : {"", "grid.list_close_first=true"}) {
        const bool list = skin != "grid.list_skin=0";
        if (!list && !order.empty()) continue;
        SCOPED_TRACE(std::string(dsph ? "DualSPHysics' dam break" : "the default dam break") + ", " + extent + ", " +
                     (skin.empty() ? "the pair list (grid.list_skin, the default)" : skin) + (order.empty() ? "" : ", " + order));
        std::vector<std::string> base = {extent};
        if (!skin.empty()) base.push_back(skin);
        if (!order.empty()) base.push_back(order);
        Simulation cpu = gridSim("cpu", dsph, base);
        const HostState start = jittered(cpu);
        const Trace c = runSteps(cpu, start, N, kept);
        ASSERT_EQ(cpu.timeSteps().eulerSteps, 1);
        ASSERT_LT(cpu.timeSteps().min, cpu.timeSteps().max);
        if (list) {
          // The list was walked between its builds.
          const PairListCounters l = cpu.ngridSolver()->pairListCounters();
          if (skin.empty()) ASSERT_GT(l.interactions, l.builds);
          ASSERT_GE(l.builds, skin.empty() ? 1 : 5);
        }
        // With the list: the three walks, and the list itself walked where the CPU walks its inner list
        // (grid.list_inner_skin: the same bits). Without: gpu.gather, and the exact grid's kernel for
        // "tiled" (the flattened queues too).
        std::vector<std::vector<std::string>> kernels = {{"gpu.gather=tiled"},
                                                         {"gpu.gather=tiled", "gpu.list_walk=plain"},
                                                         {"gpu.gather=tiled", "gpu.list_walk=fused"}};
        if (list) kernels.push_back({"gpu.gather=tiled", "gpu.list_build=thread"});
        if (list && skin.empty()) kernels.push_back({"gpu.gather=tiled", "grid.list_inner_skin=0"});
        if (!skin.empty() && list) {  // no room in the one-pass build: groups outgrow it and are moved
          kernels.push_back({"gpu.gather=tiled", "gpu.list_room=0"});
          kernels.push_back({"gpu.gather=tiled", "gpu.list_room=0", "gpu.list_build=thread"});
        }
        if (!list)
          kernels = {{"gpu.gather=tiled"}, {"gpu.gather=tiled", "gpu.exact_kernel=flat"}, {"gpu.gather=tiled1"},
                     {"gpu.gather=tiled4"}, {"gpu.gather=direct"}};
        for (const auto& sets : kernels) {
          std::string name = sets[0];
          for (std::size_t k = 1; k < sets.size(); ++k) name += ", " + sets[k];
          SCOPED_TRACE(name);
          std::vector<std::string> all = base;
          all.insert(all.end(), sets.begin(), sets.end());
          Simulation gpu = gridSim("cuda", dsph, all);
          std::printf("[exact grid, %s, %s%s] %s\n", dsph ? "dsph" : "default", list ? "pair list, " : "", name.c_str(),
                      gpu.solver().device().c_str());
          expectSameRun(c, runSteps(gpu, start, N, kept));
          if (list) {
            const PairListCounters lc = cpu.ngridSolver()->pairListCounters(), lg = gpu.ngridSolver()->pairListCounters();
            EXPECT_EQ(lg.builds, lc.builds);
            if (std::find(sets.begin(), sets.end(), "gpu.list_room=0") != sets.end()) EXPECT_GT(lg.relocations, 0);
            if (std::find(sets.begin(), sets.end(), "grid.list_inner_skin=0") == sets.end()) {
              EXPECT_EQ(lg.prunes, lc.prunes);
              EXPECT_EQ(lg.innerCandidates, lc.innerCandidates);  // the same inner list
            } else {
              EXPECT_EQ(lg.prunes, 0);
            }
          }
        }
      }
}

TEST_F(GpuTest, ReproducibleExactGridMuellerEqualsCpu) {
  SKIP_UNLESS_REPRODUCIBLE("the bit-equal Mueller state on the exact grid");
  const std::vector<std::string> sets = {"physics.model=mueller", "physics.spacing=0.02"};
  SimulationOptions o;
  o.neighbors = "grid";
  o.backend = "cpu";
  Simulation cpu(defaultScene(sets), o);
  o.backend = "cuda";
  Simulation gpu(defaultScene(sets), o);
  for (int step = 1; step <= 20; ++step) {
    cpu.advance();
    gpu.advance();
  }
  const HostState a = cpu.fetch(), b = gpu.fetch();
  ASSERT_EQ(a.dims, b.dims);
  EXPECT_SAME_STATE(a, b);
}

// The fast build (FMA contraction): one step within 8 ulps plus 1e-3 of each particle's displacement.
TEST_F(GpuTest, FastBuildExactGridOneStepWithinTolerance) {
  for (bool dsph : {false, true})
    for (const char* kernel : {"queued", "flat"}) {
      SCOPED_TRACE(std::string(dsph ? "DualSPHysics' dam break" : "the default dam break") + ", gpu.exact_kernel = " +
                   kernel);
      Simulation cpu = gridSim("cpu", dsph), gpu = gridSim("cuda", dsph, {std::string("gpu.exact_kernel=") + kernel});
      const HostState start = jittered(cpu);
      cpu.restore(RunPoint{}, start);
      gpu.restore(RunPoint{}, start);
      cpu.advance();
      gpu.advance();
      EXPECT_NEAR(gpu.timeSteps().last, cpu.timeSteps().last, 1e-4 * cpu.timeSteps().last);
      const HostState a = cpu.fetch(), b = gpu.fetch();
      const std::map<std::uint32_t, Vec4> x0 = positionsById(start), xg = positionsById(b);
      double worst = 0;
      for (std::size_t c = 0; c < a.size(); ++c)
        if (a.id[c] < a.nFluid())
          worst = std::max(worst, positionErrorOverTolerance(a.posp[c], xg.at(a.id[c]), x0.at(a.id[c]), 1e-3, 0.0));
      std::printf("[exact grid, fast build, 1 step, %s, %s] max position error / tolerance %.3g\n",
                  dsph ? "dsph" : "default", kernel, worst);
      EXPECT_LE(worst, 1.0);
    }
}

// Memory: the state, its Verlet memory and results, the sort scratch and the search's arrays, per
// real particle, on DualSPHysics' dam break (the race's case; issue: at most 120 bytes without the
// pair list). The pair list adds its candidates (4 bytes each, a group of 32 lists padded to its
// longest: at most twice the candidates here), the counts and the reference positions (20 bytes a
// cell), and room to grow (1/8); the inner list the same again.
TEST_F(GpuTest, ExactGridBytesPerParticle) {
  Simulation search = gridSim("cuda", true, {"physics.spacing=0.01", "grid.list_skin=0"});
  for (int step = 0; step < 3; ++step) search.advance();
  std::printf("[exact grid, no list] %u particles in %zu cells, %zu bytes per particle\n", search.particles(),
              search.dims().cells(), search.bytesPerParticle());
  EXPECT_LE(search.bytesPerParticle(), 120u);
  Simulation listed = gridSim("cuda", true, {"physics.spacing=0.01"});
  for (int step = 0; step < 3; ++step) listed.advance();
  const PairListCounters l = listed.ngridSolver()->pairListCounters();
  const double perParticle = double(l.candidates) / double(listed.particles());
  const double cellsPerParticle = double(listed.dims().cells()) / double(listed.particles());
  std::printf("[exact grid, pair list] %.1f candidates per particle, %zu bytes per particle\n", perParticle,
              listed.bytesPerParticle());
  // The inner list (grid.list_inner_skin, the default) as many slots again, its counts and
  // reference positions 20 bytes a cell more.
  const double lists = listed.ngridSolver()->innerListOn() ? 2.0 : 1.0;
  EXPECT_LE(double(listed.bytesPerParticle()), 120.0 + lists * (4.0 * 2.0 * perParticle + 1024.0 / 32) +
                                                   (20.0 + 20.0 * lists) * cellsPerParticle);  // padding under 2x
}

}  // namespace
}  // namespace ngrid::gputest
