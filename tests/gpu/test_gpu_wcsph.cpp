// The weakly compressible SPH model (physics.model = "wcsph", the default) on the GPU against the CPU
// backend, on the default dam break at dp = 0.025 m: about 2,400 fluid particles in walls of about
// 10,000 boundary particles, the air of the tank's lattice filled with void cells, the stencil
// derived from the support (radius 6 at coefh 1: 1,189 cells). Most tests start from the placed
// state with the fluid jittered by up to 0.2 dp: the first passes then sort for real, and the density
// errors drive accelerations of about 150 m/s^2.
//
// Reproducible build (-DNGRID_REPRODUCIBLE=ON): bit for bit, the interaction's results and maxima and
// the integrated state (the Verlet memory included) with every gather kernel and staging, on whole
// grids and on the layer ranges that slabs use; the state, every time step and Simulation::time()
// after 45 steps (an Euler step at 40) with every gpu.gather, and the comparator likewise; probe sums
// within 1e-12 (the GPU adds its partial sums in another order). Fast build: one step within stated
// tolerances, and 200 steps by statistics (no NaN, energy within 1%).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "gpu_test_util.hpp"
#include "src/diagnostics.hpp"
#include "src/scene.hpp"
#include "src/simulation.hpp"
#include "src/time_step.hpp"
#include "tests/test_solid_tank.hpp"

namespace ngrid::gputest {
namespace {

Scene wcsphScene(const std::vector<std::string>& sets = {}) {
  std::vector<std::string> all{"physics.model=wcsph", "physics.spacing=0.025"};
  all.insert(all.end(), sets.begin(), sets.end());
  return defaultScene(all);
}

Simulation wcsphSim(const std::string& backend, const std::vector<std::string>& sets = {},
                    const std::string& neighbors = "stencil") {
  SimulationOptions o;
  o.backend = backend;
  o.neighbors = neighbors;
  return Simulation(wcsphScene(sets), o);
}

// The state of sim with every fluid particle moved by up to 0.2 dp on each axis (fixed seed); the
// boundary particles and the Verlet memory as they are.
HostState jitteredStart(Simulation& sim) { return jitteredFluid(sim.fetch(), sim.scene().spacing, 5); }

// The same start on every simulation of a test: restored as from a checkpoint at step 0.
void startFrom(Simulation& sim, const HostState& s) { sim.restore(RunPoint{}, s); }

bool sameMaxima(const StepMaxima& a, const StepMaxima& b) {
  return bits(a.aceMax2) == bits(b.aceMax2) && bits(a.viscMax) == bits(b.viscMax) && bits(a.velMax2) == bits(b.velMax2);
}

std::string describe(const StepMaxima& m) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "{aceMax2 %.9g, viscMax %.9g, velMax2 %.9g}", m.aceMax2, m.viscMax, m.velMax2);
  return buf;
}

// Probes of the dam break's column (0.3 x 0.25 x 0.5 m at x = 0): height gauges, pressure points at
// two depths and beside a wall, and a dry point (0 Pa).
std::vector<ProbePoint> damProbes() {
  return {{0.15f, 0.125f, 0.0f, kProbeHeight},   {0.05f, 0.05f, 0.0f, kProbeHeight},
          {0.15f, 0.125f, 0.1f, kProbePressure}, {0.15f, 0.125f, 0.3f, kProbePressure},
          {0.01f, 0.125f, 0.05f, kProbePressure}, {0.8f, 0.125f, 0.5f, kProbePressure}};
}

// Two sets of probe sums (or readings) of the same particles: equal within 1e-12 relative (the
// GPU's double additions run in another order), zero where the other is zero.
void expectProbeSumsNear(const std::vector<double>& a, const std::vector<double>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t q = 0; q < a.size(); ++q)
    EXPECT_LE(std::fabs(a[q] - b[q]), 1e-12 * std::max(std::fabs(a[q]), std::fabs(b[q])))
        << "probe sum " << q << ": cpu " << a[q] << ", gpu " << b[q];
}

// What a backend makes of a state: the interaction over `ranges` of layers (maxima merged), its
// results (buffer B's posp, on both backends), then one step of layers [i0, i1).
struct Outcome {
  StepMaxima maxima, afterTake;
  HostState results, state;
  std::vector<double> probes;
  long long bad = -1;
};

Outcome runInteraction(NgridBackend& b, const HostState& s, const std::vector<std::pair<int, int>>& ranges, int i0,
                       int i1, const VerletStep& vs) {
  Outcome o;
  b.load(s);
  for (const auto& r : ranges) b.interact(r.first, r.second);
  o.maxima = b.takeMaxima();
  o.afterTake = b.takeMaxima();
  b.getLayers(Buffer::B, 0, s.dims.nz, o.results);
  b.integrate(i0, i1, vs);
  b.fetch(o.state);
  o.probes = b.probeSums(damProbes(), i0, i1);
  o.bad = b.firstBadCell();
  return o;
}

long long firstResultDifference(const HostState& a, const HostState& b) {
  if (a.size() != b.size()) return 0;
  for (std::size_t c = 0; c < a.size(); ++c)
    if (!sameBits(a.posp[c], b.posp[c])) return (long long)c;
  return -1;
}

// One sub-stage at a time on the same input (3 steps into the jittered start, so that the Verlet
// memory differs from the state): the interaction's maxima and per-cell results, and the Verlet and
// the Euler step after it, with every gather kernel, both stagings of the tiled interaction, the
// derived stencil, one of radius 4 (where the ring fits the largest tile) and one of radius 7 (where
// the ring fits only 16 x 8 with 2 cells a thread, 16 x 4 with 4), and the derived stencil in reverse
// order (one cell a thread, the program in that order); then on layer ranges as the slabs use them,
// the interaction in three calls whose maxima merge.
TEST_F(GpuTest, ReproducibleWcsphInteractionAndIntegrationEqualCpu) {
  SKIP_UNLESS_REPRODUCIBLE("bit-equal WCSPH interaction and integration");
  Simulation sim = wcsphSim("cpu");
  startFrom(sim, jitteredStart(sim));
  for (int i = 0; i < 3; ++i) sim.advance();
  const HostState s = sim.fetch();
  const int nz = s.dims.nz;
  ASSERT_TRUE(s.withPrev);
  ASSERT_GE(nz, 9);
  const double dt = sim.timeSteps().last;
  const std::vector<CellOffset> derived = sim.stencil(), radius4 = buildStencil(StencilSpec{4, 4, 4, true}),
                                radius7 = buildStencil(StencilSpec{7, 7, 7, true});
  const std::vector<CellOffset> reversed(derived.rbegin(), derived.rend());
  ASSERT_GT(derived.size(), radius4.size()) << "the derived stencil should be the deep one";
  struct Setup {
    const char* name;
    std::vector<std::pair<int, int>> ranges;
    int i0, i1;
    bool euler;
  };
  const Setup setups[] = {{"whole grid, Verlet step", {{0, nz}}, 0, nz, false},
                          {"whole grid, Euler step", {{0, nz}}, 0, nz, true},
                          {"layer ranges", {{2, nz - 3}, {nz - 3, nz}, {0, 2}}, 3, nz - 5, false}};
  struct Case {
    std::string gather, staging;
    const std::vector<CellOffset>* stencil;
  };
  std::vector<Case> cases;
  for (const char* gather : {"tiled", "tiled1", "tiled4"})
    for (const char* staging : {"auto", "ring", "stream"})
      for (const auto* st : {&derived, &radius4, &radius7}) cases.push_back({gather, staging, st});
  cases.push_back({"tiled", "auto", &reversed});
  cases.push_back({"tiled", "stream", &reversed});
  cases.push_back({"direct", "auto", &derived});
  cases.push_back({"direct", "auto", &radius4});
  // The CPU's outcomes, once per stencil and set-up.
  std::map<std::pair<const std::vector<CellOffset>*, int>, Outcome> cpuOut;
  for (const auto* st : {&derived, &radius4, &radius7, &reversed})
    for (int u = 0; u < 3; ++u) {
      auto cpu = makeNgridBackend(BackendKind::Cpu, 0);
      cpu->setParams(sim.params(), *st);
      const Outcome& o = cpuOut[{st, u}] =
          runInteraction(*cpu, s, setups[u].ranges, setups[u].i0, setups[u].i1, verletCoefficients(dt, setups[u].euler));
      ASSERT_GT(o.maxima.aceMax2, 0.0f);
      ASSERT_GT(o.maxima.viscMax, 0.0f);
      ASSERT_GT(o.maxima.velMax2, 0.0f);
      ASSERT_EQ(o.bad, -1);
    }
  for (const Case& cs : cases) {
    const std::string name = cs.gather + ", staging " + cs.staging + ", stencil of " +
                             std::to_string(cs.stencil->size()) + " cells" + (cs.stencil == &reversed ? " reversed" : "");
    SCOPED_TRACE(name);
    GpuTuning t;
    t.gather = cs.gather;
    t.staging = cs.staging;
    auto gpu = makeNgridBackend(BackendKind::Cuda, 0, t);
    gpu->setParams(sim.params(), *cs.stencil);
    const std::string dev = gpu->device();
    std::printf("[wcsph interaction, %s] %s\n", name.c_str(), dev.c_str());
    // The kernels this case means to test are the ones that ran.
    const std::string ran = cs.gather == "direct" ? "interaction direct" : "interaction tiled";
    EXPECT_NE(dev.find(ran), std::string::npos) << dev;
    if (cs.staging != "auto") {
      EXPECT_EQ(dev.find("stream") != std::string::npos, cs.staging == "stream") << dev;
    }
    for (int u = 0; u < 3; ++u) {
      SCOPED_TRACE(setups[u].name);
      const Outcome g = runInteraction(*gpu, s, setups[u].ranges, setups[u].i0, setups[u].i1, verletCoefficients(dt, setups[u].euler));
      const Outcome& c = cpuOut.at({cs.stencil, u});
      EXPECT_TRUE(sameMaxima(c.maxima, g.maxima)) << "cpu " << describe(c.maxima) << ", gpu " << describe(g.maxima);
      EXPECT_TRUE(sameMaxima(StepMaxima{}, g.afterTake)) << "takeMaxima did not reset: " << describe(g.afterTake);
      const long long r = firstResultDifference(c.results, g.results);
      EXPECT_EQ(r, -1) << "interaction result differs at " << describeCell(c.results, r) << "\n vs "
                       << describeCell(g.results, r);
      EXPECT_SAME_STATE(c.state, g.state);
      expectProbeSumsNear(c.probes, g.probes);
      EXPECT_EQ(g.bad, -1);
    }
  }
}

// The whole run: 45 steps from the jittered start (past the Euler step at 40, the shape checks every
// 10 steps and the finite checks every 20), the CPU once, then the GPU with every gpu.gather: every
// step's dt and the simulated time equal, the state (Verlet memory included) equal at steps on both
// sides of the Euler step, the same re-layouts, and the probes' sums within 1e-12.
TEST_F(GpuTest, ReproducibleWcsphEqualsCpuForNSteps) {
  SKIP_UNLESS_REPRODUCIBLE("the bit-equal WCSPH state after N steps");
  const int N = 45;
  const std::vector<int> checked = {1, 2, 10, 20, 39, 40, 41, N};
  Simulation cpu = wcsphSim("cpu");
  const HostState start = jitteredStart(cpu);
  startFrom(cpu, start);
  std::vector<double> times, dts;
  std::map<int, HostState> states;
  for (int step = 1; step <= N; ++step) {
    cpu.advance();
    times.push_back(cpu.time());
    dts.push_back(cpu.timeSteps().last);
    if (std::find(checked.begin(), checked.end(), step) != checked.end()) states[step] = cpu.fetch();
  }
  ASSERT_EQ(cpu.timeSteps().eulerSteps, 1);
  ASSERT_LT(cpu.timeSteps().min, cpu.timeSteps().max) << "the time step never varied: the test would not see it";
  const std::vector<double> cpuProbes = cpu.solver().probeSums(damProbes());
  for (const char* gather : {"tiled", "tiled1", "tiled4", "direct"}) {
    SCOPED_TRACE(std::string("gpu.gather = ") + gather);
    Simulation gpu = wcsphSim("cuda", {std::string("gpu.gather=") + gather});
    std::printf("[wcsph, %s] %s\n", gather, gpu.solver().device().c_str());
    startFrom(gpu, start);
    for (int step = 1; step <= N; ++step) {
      gpu.advance();
      SCOPED_TRACE("step " + std::to_string(step));
      ASSERT_EQ(gpu.timeSteps().last, dts[step - 1]) << "the time step (from the interaction's maxima) differs";
      ASSERT_EQ(gpu.time(), times[step - 1]);
      if (states.count(step)) {
        const HostState b = gpu.fetch();
        ASSERT_EQ(b.dims, states[step].dims);
        EXPECT_SAME_STATE(states[step], b);
      }
    }
    EXPECT_EQ(gpu.timeSteps().eulerSteps, 1);
    EXPECT_EQ(gpu.timeSteps().min, cpu.timeSteps().min);
    EXPECT_EQ(gpu.timeSteps().max, cpu.timeSteps().max);
    EXPECT_EQ(gpu.relayouts().size(), cpu.relayouts().size());
    expectProbeSumsNear(cpuProbes, gpu.solver().probeSums(damProbes()));
  }
}

// The comparator (--neighbors uniform) under WCSPH: its build carries the Verlet memory, the
// interaction fills the results array, the integration runs on the sorted buffer, which becomes the
// state. Reproducible build: 45 steps from the jittered start bit for bit, every dt and the time
// equal, probe sums within 1e-12; fast build: one step, the same cell order and positions within
// 8 ulps plus 1e-3 of the step's displacement.
TEST_F(GpuTest, WcsphComparatorEqualsCpuComparator) {
  const bool repro = cuda::reproducibleBuild();
  Simulation cpu = wcsphSim("cpu", {}, "uniform"), gpu = wcsphSim("cuda", {}, "uniform");
  const HostState start = jitteredStart(cpu);
  startFrom(cpu, start);
  startFrom(gpu, start);
  const int N = repro ? 45 : 1;
  for (int step = 1; step <= N; ++step) {
    cpu.advance();
    gpu.advance();
    if (repro) {
      SCOPED_TRACE("step " + std::to_string(step));
      ASSERT_EQ(gpu.timeSteps().last, cpu.timeSteps().last);
      ASSERT_EQ(gpu.time(), cpu.time());
    }
  }
  const HostState a = cpu.fetch(), b = gpu.fetch();
  ASSERT_EQ(a.size(), b.size());
  ASSERT_TRUE(a.withPrev && b.withPrev);
  if (repro) {
    EXPECT_SAME_STATE(a, b);
    expectProbeSumsNear(cpu.solver().probeSums(damProbes()), gpu.solver().probeSums(damProbes()));
    return;
  }
  const std::map<std::uint32_t, Vec4> x0 = positionsById(start);
  double worst = 0;
  for (std::size_t c = 0; c < a.size(); ++c) {
    ASSERT_EQ(a.id[c], b.id[c]) << "sorted position " << c;
    worst = std::max(worst, positionErrorOverTolerance(a.posp[c], b.posp[c], x0.at(a.id[c]), 1e-3, 0.0));
  }
  std::printf("[wcsph comparator, fast build, 1 step] max position error / tolerance %.3g\n", worst);
  EXPECT_LE(worst, 1.0);
}

// Fast build (the reproducible one must match exactly): one step from the jittered start. The passes
// see the same input, so the grid is the same. FMA contraction changes each pair term and partial sum
// by an ulp or so. Summed in stencil order (the layers below first) the partial sums of the pressure
// terms reach about 2,000 m/s^2 in the hydrostatic column before the layers above cancel them to
// about g, so the acceleration's error reaches about 0.02 m/s^2 at worst (170 ulps of 2,000), far
// above 1e-5 |a| where |a| is small: hence floors in the largest speed. Tolerances: dt (from the
// maxima) 1e-4 relative; positions 8 ulps + 1e-3 of the step's displacement + 1e-3 |a|max dt^2 / 2;
// velocities 1e-3 |v| + 1e-3 |v|max; densities 1e-5 relative; pressures 1e-5 B; the Verlet memory
// (the start's velocity and density) exactly.
TEST_F(GpuTest, FastBuildWcsphOneStepWithinTolerance) {
  Simulation cpu = wcsphSim("cpu"), gpu = wcsphSim("cuda");
  const HostState start = jitteredStart(cpu);
  startFrom(cpu, start);
  startFrom(gpu, start);
  cpu.advance();
  gpu.advance();
  const double dt = cpu.timeSteps().last, dtRel = std::fabs(gpu.timeSteps().last - dt) / dt;
  const HostState a = cpu.fetch(), b = gpu.fetch();
  ASSERT_EQ(a.dims, b.dims);
  const std::map<std::uint32_t, Vec4> x0 = positionsById(start);
  // |a|max from the CPU's step: v = a 2 dt from rest (a Verlet step).
  double vmax = 0;
  for (std::size_t c = 0; c < a.size(); ++c)
    if (a.id[c] < a.nFluid())
      vmax = std::max(vmax, std::sqrt(double(a.veld[c].x) * a.veld[c].x + double(a.veld[c].y) * a.veld[c].y +
                                      double(a.veld[c].z) * a.veld[c].z));
  const double amax = vmax / (2.0 * dt);
  ASSERT_GT(amax, 10.0) << "the jittered start should drive the fluid";
  double worstX = 0, worstV = 0, rhoRel = 0, pAbs = 0, maxAbs = 0;
  long prevDiffer = 0;
  for (std::size_t c = 0; c < a.size(); ++c) {
    ASSERT_EQ(a.id[c], b.id[c]) << "the grid arrangement differs at cell " << c;
    if (!isActive(a.id[c], a.nReal)) continue;
    worstX = std::max(worstX, positionErrorOverTolerance(a.posp[c], b.posp[c], x0.at(a.id[c]), 1e-3,
                                                         1e-3 * amax * 0.5 * dt * dt));
    const float va[3] = {a.veld[c].x, a.veld[c].y, a.veld[c].z}, vb[3] = {b.veld[c].x, b.veld[c].y, b.veld[c].z};
    const float pa[3] = {a.posp[c].x, a.posp[c].y, a.posp[c].z}, pb[3] = {b.posp[c].x, b.posp[c].y, b.posp[c].z};
    for (int ax = 0; ax < 3; ++ax) {
      const double ev = std::fabs(double(va[ax]) - vb[ax]);
      worstV = std::max(worstV, ev / (1e-3 * std::fabs(double(va[ax])) + 1e-3 * vmax));
      maxAbs = std::max({maxAbs, std::fabs(double(pa[ax]) - pb[ax]), ev});
    }
    rhoRel = std::max(rhoRel, std::fabs(double(a.veld[c].w) - b.veld[c].w) / std::fabs(double(a.veld[c].w)));
    pAbs = std::max(pAbs, std::fabs(double(a.posp[c].w) - b.posp[c].w));
    prevDiffer += sameBits(a.prev[c], b.prev[c]) ? 0 : 1;
  }
  const double taitB = cpu.params().taitB;
  std::printf("[wcsph fast vs cpu, 1 step%s] dt relative error %.3g; position error / tolerance %.3g, velocity error "
              "/ tolerance %.3g (|a|max %.4g m/s^2); density relative error %.3g; pressure error %.3g Pa (B = %.4g Pa)\n",
              cuda::reproducibleBuild() ? ", reproducible build" : ", fast build", dtRel, worstX, worstV, amax, rhoRel,
              pAbs, taitB);
  EXPECT_LE(dtRel, 1e-4);
  EXPECT_LE(worstX, 1.0);
  EXPECT_LE(worstV, 1.0);
  EXPECT_LE(rhoRel, 1e-5);
  EXPECT_LE(pAbs, 1e-5 * taitB);
  EXPECT_EQ(prevDiffer, 0) << "the Verlet memory after one step is the start's velocity and density";
  if (cuda::reproducibleBuild()) {
    EXPECT_EQ(dtRel, 0.0);
    EXPECT_EQ(maxAbs, 0.0);
    EXPECT_EQ(rhoRel, 0.0);
  }
}

// Over 200 steps of the dam break (from its placed start) the builds diverge by ulps that the flow
// amplifies, so they are compared by statistics: no NaN or Inf, the mechanical energy within 1% of
// the CPU's and never 1% above its start (the model loses energy), the kinetic energy within 5% of
// the CPU's, the simulated time within 1e-3, the sampled recall within 0.01.
TEST_F(GpuTest, FastBuildWcsphLongRunStatistics) {
  const int steps = 200;
  Simulation cpu = wcsphSim("cpu"), gpu = wcsphSim("cuda");
  const double e0 = computeDiagnostics(cpu.fetch(), cpu.params()).total();
  for (int i = 0; i < steps; ++i) cpu.advance(), gpu.advance();
  const HostState a = cpu.fetch(), b = gpu.fetch();
  EXPECT_EQ(gpu.solver().firstBadCell(), -1);
  EXPECT_TRUE(allFinite(b));
  const Diagnostics da = computeDiagnostics(a, cpu.params()), db = computeDiagnostics(b, gpu.params());
  const double ra = cpu.recall().recall, rb = gpu.recall().recall;
  std::printf("[wcsph long run, %d steps] time cpu %.6g s gpu %.6g s; energy cpu %.6g J gpu %.6g J (start %.6g J); "
              "kinetic cpu %.4g J gpu %.4g J; recall cpu %.4f gpu %.4f\n",
              steps, cpu.time(), gpu.time(), da.total(), db.total(), e0, da.kinetic, db.kinetic, ra, rb);
  EXPECT_NEAR(db.total(), da.total(), 0.01 * std::fabs(da.total()));
  EXPECT_LE(db.total(), e0 + 0.01 * std::fabs(e0));
  ASSERT_GT(da.kinetic, 0.0);
  EXPECT_NEAR(db.kinetic, da.kinetic, 0.05 * da.kinetic);
  EXPECT_NEAR(gpu.time(), cpu.time(), 1e-3 * cpu.time());
  EXPECT_NEAR(rb, ra, 0.01);
}

// getLayers and setLayers of A with and without the Verlet memory as the CPU (the cross-rank sort
// moves it, the halo exchange does not); integrate() refuses a state without one; a planted NaN is
// flagged through the integration as the CPU flags it, and stays flagged.
TEST_F(GpuTest, WcsphLayersPrevAndBadCellAsCpu) {
  Simulation sim = wcsphSim("cpu");
  for (int i = 0; i < 3; ++i) sim.advance();
  const HostState s = sim.fetch();
  const int nz = s.dims.nz;
  ASSERT_GE(nz, 7);
  auto cpu = makeNgridBackend(BackendKind::Cpu, 0);
  auto gpu = makeNgridBackend(BackendKind::Cuda, 0);
  for (auto* b : {cpu.get(), gpu.get()}) {
    b->setParams(sim.params(), sim.stencil());
    b->load(s);
  }
  for (bool withPrev : {false, true}) {
    HostState la, lb;
    la.withPrev = lb.withPrev = withPrev;
    cpu->getLayers(Buffer::A, 2, 3, la);
    gpu->getLayers(Buffer::A, 2, 3, lb);
    EXPECT_EQ(lb.prev.size(), withPrev ? lb.size() : 0u);
    EXPECT_SAME_STATE(la, lb);
  }
  HostState in;
  in.withPrev = true;
  cpu->getLayers(Buffer::A, 5, 2, in);
  for (auto& m : in.prev) m.x += 1.0f;
  for (auto& p : in.posp) p.w = 7.0f;
  HostState noPrev = in;
  noPrev.withPrev = false;
  noPrev.prev.clear();
  for (auto& p : noPrev.posp) p.w = 9.0f;
  for (auto* b : {cpu.get(), gpu.get()}) {
    b->setLayers(Buffer::A, 1, 2, in);
    b->setLayers(Buffer::A, 4, 2, noPrev);
  }
  HostState fa, fb;
  cpu->fetch(fa);
  gpu->fetch(fb);
  EXPECT_SAME_STATE(fa, fb);
  const std::size_t layer = std::size_t(s.dims.nx) * s.dims.ny;
  EXPECT_TRUE(sameBits(fb.prev[layer], in.prev[0])) << "setLayers with the Verlet memory did not write it";
  EXPECT_TRUE(sameBits(fb.prev[4 * layer], s.prev[4 * layer])) << "setLayers without the Verlet memory changed it";

  // No Verlet memory: integrate() is refused, as on the CPU; on the comparator too.
  {
    HostState mueller = s;
    mueller.withPrev = false;
    mueller.prev.clear();
    gpu->load(mueller);
    EXPECT_THROW(gpu->integrate(0, nz, verletCoefficients(1e-4, false)), std::logic_error);
    auto uni = makeUniformBackend(BackendKind::Cuda, 0);
    uni->setParams(sim.params(), uniformGridFor(sim.scene(), sim.params().h, 4 * sim.scene().spacing));
    uni->load(mueller);
    uni->build();
    EXPECT_THROW(uni->integrate(verletCoefficients(1e-4, false)), std::logic_error);
  }

  // NaN velocities in two fluid particles: their neighbours' sums turn NaN, the integration flags them.
  HostState bad = s;
  std::size_t planted = 0;
  for (std::size_t c = bad.size() / 3; c < bad.size() && planted < 2; c += 97)
    if (bad.id[c] < bad.nFluid()) bad.veld[c].x = NAN, ++planted;
  ASSERT_EQ(planted, 2u);
  StepMaxima m[2];
  for (int b = 0; b < 2; ++b) {
    NgridBackend& bk = b ? *gpu : *cpu;
    bk.load(bad);
    EXPECT_EQ(bk.firstBadCell(), -1);
    bk.interact(0, nz);
    m[b] = bk.takeMaxima();
    bk.integrate(0, nz, verletCoefficients(sim.timeSteps().last, false));
  }
  const long long ca = cpu->firstBadCell(), cb = gpu->firstBadCell();
  ASSERT_GE(cb, 0);
  EXPECT_GE(ca, 0);
  HostState after;
  gpu->fetch(after);
  EXPECT_FALSE(std::isfinite(after.posp[cb].x) && std::isfinite(after.veld[cb].x) && std::isfinite(after.veld[cb].w))
      << describeCell(after, cb);
  // The NaN pairs are left out of the maxima on both (no comparison with NaN passes).
  EXPECT_TRUE(std::isfinite(m[1].aceMax2) && std::isfinite(m[1].viscMax) && std::isfinite(m[1].velMax2));
  if (cuda::reproducibleBuild()) {
    EXPECT_EQ(ca, cb);
    EXPECT_TRUE(sameMaxima(m[0], m[1])) << "cpu " << describe(m[0]) << ", gpu " << describe(m[1]);
  }
  // Sticky: a later call does not change it.
  gpu->interact(0, nz);
  gpu->takeMaxima();
  gpu->integrate(0, nz, verletCoefficients(sim.timeSteps().last, false));
  EXPECT_EQ(gpu->firstBadCell(), cb);
}

// Device memory: the neighbourhood grid keeps WCSPH in its two buffers (72 bytes per cell: the
// Verlet memory in B's veld, the results in B's posp) plus the small arrays (stencil program, flags,
// maxima, probe sums); the comparator adds a Verlet memory per buffer and a results array (48
// bytes) to its 72 + 16 (cell keys and sort indices, double-buffered).
TEST_F(GpuTest, WcsphDeviceMemoryIsAccountedFor) {
  Simulation ng = wcsphSim("cuda"), un = wcsphSim("cuda", {}, "uniform");
  ng.solver().probeSums(damProbes());
  un.solver().probeSums(damProbes());
  const double cells = double(ng.dims().cells()), real = double(ng.particles());
  const double perCell = double(ng.solver().deviceBytes()) / cells;
  const double perReal = double(un.solver().deviceBytes()) / real;
  std::printf("[wcsph device memory] ngrid %.2f bytes per cell (%zu per particle), comparator %.2f bytes per particle\n",
              perCell, ng.bytesPerParticle(), perReal);
  EXPECT_GE(perCell, 72.0);
  EXPECT_LT(perCell, 80.0);
  EXPECT_GE(perReal, 72.0 + 16.0 + 48.0);
}


// An output's diagnostics summed on the card (Simulation::diagnostics, kernels/cuda/state_sums.cu)
// against those of the state fetched to the host, with both searches, after the fluid has moved: the
// counts, least and largest values equal, the sums equal to round-off (the card adds in blocks, the
// host in cell order); and the card's sums of the same state at a second call the same bits.
TEST_F(GpuTest, DiagnosticsSummedOnTheCardEqualTheFetchedStates) {
  for (const char* neighbors : {"grid", "uniform"}) {
    const Scene sc = test::solidTank(neighbors, 0.01);
    SimulationOptions o;
    o.backend = "cuda";
    Simulation sim(sc, o);
    for (int i = 0; i < 60; ++i) sim.advance();
    const Diagnostics a = sim.diagnostics(), again = sim.diagnostics();
    const Diagnostics b = computeDiagnostics(sim.fetch(), sim.params(), &sc);
    ASSERT_GT(b.kinetic, 0.0) << neighbors << ": the fluid moves";
    test::expectSameDiagnostics(a, b, 1e-12, neighbors);
    EXPECT_EQ(again.kinetic, a.kinetic) << neighbors << ": the card's sums are the same at every call";
    EXPECT_EQ(again.potential, a.potential) << neighbors;
  }
}

}  // namespace
}  // namespace ngrid::gputest
