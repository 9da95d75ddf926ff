// The whole step of the Mueller model (physics.model = "mueller", the paper's) on the GPU against the
// CPU backend. Reproducible build: bit for bit, the grid after the sorting passes and the whole state
// after K steps of the dam break. Fast build: after one step within a stated tolerance; over a longer
// run, recall and density spread by statistics. The WCSPH model: test_gpu_wcsph.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <unordered_map>

#include "gpu_test_util.hpp"
#include "src/scene.hpp"
#include "src/simulation.hpp"

namespace ngrid::gputest {
namespace {

// The default dam break under Mueller's model (the default scene runs WCSPH).
Simulation makeSim(const std::string& backend, const std::string& neighbors = "stencil",
                   std::vector<std::string> sets = {}) {
  SimulationOptions o;
  o.backend = backend;
  o.neighbors = neighbors;
  sets.insert(sets.begin(), "physics.model=mueller");
  return Simulation(defaultScene(sets), o);
}


// The placed state of sim, its sorting passes perturbed into real work, on both backends: the grid
// arrangement after the passes is the same on every build (sorting has no arithmetic).
void sortingPassesEqualCpu(Simulation& sim) {
  HostState s = sim.fetch();
  ASSERT_EQ(s.withPrev, sim.wcsph());
  std::mt19937 rng(11);
  std::normal_distribution<float> jitter(0.0f, float(sim.scene().spacing) * 0.3f);
  for (std::size_t c = 0; c < s.size(); ++c)
    if (isActive(s.id[c], s.nReal)) s.posp[c].x += jitter(rng), s.posp[c].y += jitter(rng), s.posp[c].z += jitter(rng);
  auto cpu = makeNgridBackend(BackendKind::Cpu, 0);
  auto gpu = makeNgridBackend(BackendKind::Cuda, 0);
  cpu->setParams(sim.params(), sim.stencil());
  gpu->setParams(sim.params(), sim.stencil());
  cpu->load(s);
  gpu->load(s);
  for (int round = 0; round < 3; ++round)
    for (int axis = 0; axis < 3; ++axis) {
      cpu->sortLines(axis, 0, s.dims.nz);
      gpu->sortLines(axis, 0, s.dims.nz);
      HostState a, b;
      cpu->fetch(a);
      gpu->fetch(b);
      SCOPED_TRACE("round " + std::to_string(round) + " axis " + std::to_string(axis));
      EXPECT_SAME_STATE(a, b);
    }
}

// Both models: Mueller's default dam break, and WCSPH's (coarser), whose state has walls of boundary
// particles and a Verlet memory, which the passes move too.
TEST_F(GpuTest, GridAfterSortingPassesEqualsCpu) {
  {
    SCOPED_TRACE("mueller");
    Simulation sim = makeSim("cpu");
    sortingPassesEqualCpu(sim);
  }
  {
    SCOPED_TRACE("wcsph");
    SimulationOptions o;
    o.backend = "cpu";
    Simulation sim(defaultScene({"physics.spacing=0.025"}), o);
    sortingPassesEqualCpu(sim);
  }
}

// One sub-stage at a time on the same input: density A -> B and forces B -> A, with every gather
// kernel, and with the stencil in another order (which the tiled kernels keep).
TEST_F(GpuTest, ReproducibleDensityAndForcesEqualCpu) {
  SKIP_UNLESS_REPRODUCIBLE("bit-equal density and forces");
  Simulation sim = makeSim("cpu");
  for (int i = 0; i < 5; ++i) sim.advance();
  const HostState s = sim.fetch();
  std::vector<CellOffset> reversed(sim.stencil().rbegin(), sim.stencil().rend());
  struct Case {
    const char* gather;
    const std::vector<CellOffset>* stencil;
  };
  for (const Case& cs : {Case{"tiled", &sim.stencil()}, Case{"tiled1", &sim.stencil()}, Case{"tiled4", &sim.stencil()},
                         Case{"direct", &sim.stencil()}, Case{"tiled", &reversed}}) {
    SCOPED_TRACE(std::string(cs.gather) + (cs.stencil == &reversed ? ", reversed stencil" : ""));
    auto cpu = makeNgridBackend(BackendKind::Cpu, 0);
    GpuTuning t;
    t.gather = cs.gather;
    auto gpu = makeNgridBackend(BackendKind::Cuda, 0, t);
    for (auto* b : {cpu.get(), gpu.get()}) {
      b->setParams(sim.params(), *cs.stencil);
      b->load(s);
      b->density(0, s.dims.nz);
    }
    HostState a, b;
    cpu->getLayers(Buffer::B, 0, s.dims.nz, a);
    gpu->getLayers(Buffer::B, 0, s.dims.nz, b);
    EXPECT_SAME_STATE(a, b);
    cpu->forces(0, s.dims.nz);
    gpu->forces(0, s.dims.nz);
    cpu->fetch(a);
    gpu->fetch(b);
    EXPECT_SAME_STATE(a, b);
    // Sub-ranges of layers, as the slabs of several ranks use them.
    for (auto* bk : {cpu.get(), gpu.get()}) {
      bk->load(s);
      bk->density(2, s.dims.nz - 3);
      bk->forces(3, s.dims.nz - 5);
    }
    cpu->fetch(a);
    gpu->fetch(b);
    EXPECT_SAME_STATE(a, b);
  }
}

TEST_F(GpuTest, ReproducibleDamBreakEqualsCpuForKSteps) {
  SKIP_UNLESS_REPRODUCIBLE("the bit-equal state after K steps");
  const int K = 60;  // spans shape checks (every 10 steps) and finite checks (every 20)
  Simulation cpu = makeSim("cpu"), gpu = makeSim("cuda");
  for (int step = 1; step <= K; ++step) {
    cpu.advance();
    gpu.advance();
    if (step == 1 || step % 20 == 0 || step == K) {
      const HostState a = cpu.fetch(), b = gpu.fetch();
      SCOPED_TRACE("step " + std::to_string(step));
      ASSERT_EQ(a.dims, b.dims);
      EXPECT_SAME_STATE(a, b);
    }
  }
  EXPECT_EQ(cpu.relayouts().size(), gpu.relayouts().size());
}

struct Diff {
  double maxAbs = 0, meanAbs = 0, maxUlp = 0, maxOverTol = 0;
};

// Fast build: after one step, positions within 8 ulps of the coordinate plus 1e-3 of the CPU's
// displacement in that step. Why: the passes see the same input, so the grid is the same; FMA
// contraction changes each sum and product by an ulp or so, which enters the position through
// dt^2 * a (relative error of a well under 1e-3 even where the pressure term cancels) and through
// the rounding of x + dt v (a few ulps of x).
TEST_F(GpuTest, FastBuildOneStepWithinTolerance) {
  Simulation cpu = makeSim("cpu"), gpu = makeSim("cuda");
  const HostState s0 = cpu.fetch();
  cpu.advance();
  gpu.advance();
  const HostState a = cpu.fetch(), b = gpu.fetch();
  ASSERT_EQ(a.dims, b.dims);
  std::unordered_map<std::uint32_t, Vec4> start;
  for (std::size_t c = 0; c < s0.size(); ++c) start[s0.id[c]] = s0.posp[c];
  Diff d;
  double rhoRel = 0;
  long n = 0;
  for (std::size_t c = 0; c < a.size(); ++c) {
    ASSERT_EQ(a.id[c], b.id[c]) << "the grid arrangement differs at cell " << c;
    if (!isActive(a.id[c], a.nReal)) continue;
    const Vec4 p0 = start.at(a.id[c]);
    const float pa[3] = {a.posp[c].x, a.posp[c].y, a.posp[c].z}, pb[3] = {b.posp[c].x, b.posp[c].y, b.posp[c].z};
    const float q0[3] = {p0.x, p0.y, p0.z};
    for (int ax = 0; ax < 3; ++ax) {
      const double e = std::fabs(double(pa[ax]) - double(pb[ax]));
      const double ulp = std::nextafter(std::fabs(pa[ax]), INFINITY) - std::fabs(pa[ax]);
      const double tol = 8.0 * ulp + 1e-3 * std::fabs(double(pa[ax]) - double(q0[ax]));
      d.maxAbs = std::max(d.maxAbs, e);
      d.meanAbs += e;
      d.maxUlp = std::max(d.maxUlp, e / ulp);
      d.maxOverTol = std::max(d.maxOverTol, e / tol);
    }
    rhoRel = std::max(rhoRel, std::fabs(double(a.veld[c].w) - b.veld[c].w) / std::fabs(double(a.veld[c].w)));
    ++n;
  }
  d.meanAbs /= double(3 * n);
  std::printf("[fast vs cpu, 1 step, %ld particles%s] position error: max %.3g m (%.1f ulp), mean %.3g m; "
              "max error / tolerance %.3g; density max relative error %.3g\n",
              n, cuda::reproducibleBuild() ? ", reproducible build" : ", fast build", d.maxAbs, d.maxUlp, d.meanAbs,
              d.maxOverTol, rhoRel);
  RecordProperty("max_position_error_m", std::to_string(d.maxAbs));
  RecordProperty("mean_position_error_m", std::to_string(d.meanAbs));
  EXPECT_LE(d.maxOverTol, 1.0);
  EXPECT_LE(rhoRel, 1e-5);
  if (cuda::reproducibleBuild()) EXPECT_EQ(d.maxAbs, 0.0);
}

double densitySpread(const HostState& s) {
  double sum = 0, sum2 = 0;
  long n = 0;
  for (std::size_t c = 0; c < s.size(); ++c)
    if (isActive(s.id[c], s.nReal)) sum += s.veld[c].w, sum2 += double(s.veld[c].w) * s.veld[c].w, ++n;
  const double m = sum / double(n);
  return std::sqrt(std::max(0.0, sum2 / double(n) - m * m)) / m;
}

// Over a longer run the two builds diverge (one ulp flips a sort tie), so they are compared by
// statistics: sampled recall within 0.01 and the relative density spread within 10% of the CPU's.
TEST_F(GpuTest, LongRunStatisticsMatchCpu) {
  const int steps = 300;
  Simulation cpu = makeSim("cpu"), gpu = makeSim("cuda");
  for (int i = 0; i < steps; ++i) cpu.advance(), gpu.advance();
  const double ra = cpu.recall().recall, rb = gpu.recall().recall;
  const double sa = densitySpread(cpu.fetch()), sb = densitySpread(gpu.fetch());
  std::printf("[long run, %d steps] recall cpu %.4f gpu %.4f; density spread cpu %.4g gpu %.4g\n", steps, ra, rb, sa,
              sb);
  EXPECT_NEAR(ra, rb, 0.01);
  EXPECT_NEAR(sb, sa, 0.1 * sa);
}

// getLayers, setLayers and samplePositions as the CPU; a planted NaN is reported as the CPU reports it.
TEST_F(GpuTest, LayersSamplesAndBadCellAsCpu) {
  Simulation sim = makeSim("cpu");
  HostState s = sim.fetch();
  auto cpu = makeNgridBackend(BackendKind::Cpu, 0);
  auto gpu = makeNgridBackend(BackendKind::Cuda, 0);
  for (auto* b : {cpu.get(), gpu.get()}) {
    b->setParams(sim.params(), sim.stencil());
    b->load(s);
  }
  for (std::size_t stride : {std::size_t(1), std::size_t(7), std::size_t(1000)}) {
    const auto pa = cpu->samplePositions(stride), pb = gpu->samplePositions(stride);
    ASSERT_EQ(pa.size(), pb.size());
    for (std::size_t c = 0; c < pa.size(); ++c) ASSERT_TRUE(sameBits(pa[c], pb[c])) << "sample " << c;
  }
  HostState la, lb;
  cpu->getLayers(Buffer::A, 2, 3, la);
  gpu->getLayers(Buffer::A, 2, 3, lb);
  EXPECT_SAME_STATE(la, lb);
  // Overwrite two layers of B on both, then compare B.
  for (auto& p : la.posp) p.w = 123.0f;
  cpu->setLayers(Buffer::B, 4, 2, la);
  gpu->setLayers(Buffer::B, 4, 2, la);
  cpu->getLayers(Buffer::B, 0, s.dims.nz, la);
  gpu->getLayers(Buffer::B, 0, s.dims.nz, lb);
  EXPECT_SAME_STATE(la, lb);

  EXPECT_EQ(gpu->firstBadCell(), -1);
  // Plant NaN velocities in two real particles: the forces flag them; both backends report the largest.
  HostState bad = s;
  std::size_t planted = 0;
  for (std::size_t c = bad.size() / 3; c < bad.size() && planted < 2; c += bad.size() / 5)
    if (isActive(bad.id[c], bad.nReal)) bad.veld[c].x = NAN, ++planted;
  for (auto* b : {cpu.get(), gpu.get()}) {
    b->load(bad);
    b->density(0, s.dims.nz);
    b->forces(0, s.dims.nz);
  }
  const long long ca = cpu->firstBadCell(), cb = gpu->firstBadCell();
  ASSERT_GE(cb, 0);
  HostState after;
  gpu->fetch(after);
  EXPECT_FALSE(std::isfinite(after.posp[cb].x) && std::isfinite(after.veld[cb].x)) << describeCell(after, cb);
  EXPECT_GE(ca, 0);
  // The largest bad cell of the first bad call, as the CPU; in the fast build a pair at exactly h
  // could in principle spread the NaN differently, so the equality is asserted where it must hold.
  if (cuda::reproducibleBuild()) EXPECT_EQ(ca, cb);
  // Sticky: a later clean call does not change it.
  gpu->forces(0, s.dims.nz);
  EXPECT_EQ(gpu->firstBadCell(), cb);
}

// takeTimes: per-stage CUDA-event times since the last take, and the step count of forces ends
// (WCSPH: maintenance, the interaction, the integration), on both models; and the device memory: the
// two buffers of 36 bytes a cell (WCSPH's Verlet memory and results live in buffer B) and small
// arrays. Per real particle that is under 96 bytes for Mueller's grid, whose fillers take less than
// a layer. That is the paper's stencil: the exact grid (the default search) adds its entries, their
// sort and its bins. At dp 0.02 (the default scene's spacing before it became 0.025): in a smaller
// scene the arrays of fixed size are a larger share.
TEST_F(GpuTest, StageTimesCountSteps) {
  for (const char* model : {"mueller", "wcsph"}) {
    SCOPED_TRACE(model);
    SimulationOptions o;
    o.backend = "cuda";
    o.neighbors = "stencil";
    Simulation sim(defaultScene({std::string("physics.model=") + model, "physics.spacing=0.02"}), o);
    sim.solver().takeTimes();
    for (int i = 0; i < 3; ++i) sim.advance();
    const StageTimes t = sim.solver().takeTimes();
    EXPECT_EQ(t.steps, 3);
    // The stencil builds no search: its kSearch stage stays 0, every other stage ran.
    for (int st = 0; st < kStages; ++st) {
      if (st == kSearch) EXPECT_EQ(t.ms[st], 0.0);
      else EXPECT_GT(t.ms[st], 0.0) << "stage " << st;
    }
    const StageTimes u = sim.solver().takeTimes();
    EXPECT_EQ(u.steps, 0);
    for (double ms : u.ms) EXPECT_EQ(ms, 0.0);
    const double perCell = double(sim.solver().deviceBytes()) / double(sim.dims().cells());
    EXPECT_GE(perCell, double(2 * kBytesPerParticleBuffer));
    EXPECT_LT(perCell, double(2 * kBytesPerParticleBuffer + 8));
    if (!sim.wcsph()) {
      EXPECT_LE(sim.bytesPerParticle(), 96u);
    }
  }
}

}  // namespace
}  // namespace ngrid::gputest
