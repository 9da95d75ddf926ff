// WCSPH's symplectic integrator (physics.integrator = "symplectic", kernels/symplectic_math.hpp):
// per particle, the scheme is exact for a constant force (a free particle follows the parabola over
// any sequence of steps), its density update is the midpoint rule of the continuity equation, a
// boundary particle stays put with its density at or above rho0; in a run, a particle thrown up
// under gravity follows the parabola through the step policy (the first step kh / c0, then each the
// one its predecessor chose); the scene key, its errors and the CUDA backend's refusal.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "kernels/sph_math.hpp"
#include "kernels/symplectic_math.hpp"
#include "src/scene.hpp"
#include "src/simulation.hpp"
#include "src/time_step.hpp"

namespace ngrid {
namespace {

constexpr double kG = 9.81;
constexpr float kRho0 = 1000.0f;

SphParams params() {
  SphParams p;
  p.rho0 = kRho0;
  p.mass = kRho0 * 1e-6f;
  p.gravity[2] = float(-kG);
  p.nReal = 100;
  p.nFluid = 50;  // the boundary particles take ids 50 to 99
  finishWcsphParams(p, std::sqrt(3.0) * 0.01, 20.0 * std::sqrt(kG * 0.3), 0.01, 1e-6, 0.1);
  return p;
}

// Steps that vary from one to the next (the variable step does), from 0.5 to 1.5 ms.
double stepOf(int i) { return 1e-3 * (1.0 + 0.5 * std::sin(0.7 * i)); }

TEST(Symplectic, AFreeParticleFollowsTheParabolaExactlyOverVaryingSteps) {
  const SphParams p = params();
  const double r0[3] = {0.1, 0.05, 0.02}, v0[3] = {0.3, -0.2, 1.5};
  Vec4 pos{float(r0[0]), float(r0[1]), float(r0[2]), 0}, vel{float(v0[0]), float(v0[1]), float(v0[2]), kRho0}, mem{};
  const Vec4 none{0, 0, 0, 0};  // no neighbours: gravity alone
  double t = 0, sumDt2 = 0;
  const int steps = 200;
  for (int i = 0; i < steps; ++i) {
    const double dt = stepOf(i);
    symplecticPredict(pos, vel, mem, none, 0, symplecticStage(dt, kSymplecticPredictor), p);
    symplecticCorrect(pos, vel, mem, none, 0, symplecticStage(dt, kSymplecticCorrector), p);
    t += double(float(dt));
    sumDt2 += double(float(dt)) * double(float(dt));
  }
  const double g[3] = {0, 0, -kG};
  const double x[3] = {pos.x, pos.y, pos.z}, u[3] = {vel.x, vel.y, vel.z};
  // Float rounding only: two roundings of each coordinate a step, under 3e-8 m each here.
  const double tol = 2e-5;
  // The test can fail: a first-order scheme (Euler's r += v dt, v += g dt) misses the parabola by
  // g sum(dt^2) / 2, and a corrector that moved with the half step's velocity by g sum(dt^2) / 4,
  // both far above the tolerance.
  ASSERT_GT(0.25 * kG * sumDt2, 10 * tol);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(x[a], r0[a] + v0[a] * t + 0.5 * g[a] * t * t, tol) << "axis " << a;
    EXPECT_NEAR(u[a], v0[a] + g[a] * t, 1e-5) << "axis " << a;
  }
  EXPECT_EQ(vel.w, kRho0);  // no neighbours: no density rate
}

TEST(Symplectic, TheCorrectorStartsFromStepNNotFromTheHalfStep) {
  const SphParams p = params();
  const Vec4 pos0{0.1f, 0.2f, 0.3f, 0}, vel0{1.0f, 2.0f, 3.0f, 1010.0f};
  const Vec4 resN{10.0f, 0, 0, 50.0f}, resHalf{0, 20.0f, 0, -80.0f};
  const double dt = 1e-3;
  Vec4 pos = pos0, vel = vel0, mem{};
  symplecticPredict(pos, vel, mem, resN, 3, symplecticStage(dt, kSymplecticPredictor), p);
  // The predictor: the memory holds step n; a half step of drift, kick and density.
  EXPECT_EQ(mem.x, vel0.x);
  EXPECT_EQ(mem.w, vel0.w);
  EXPECT_FLOAT_EQ(pos.x, 0.1f + 0.5e-3f * 1.0f);
  EXPECT_FLOAT_EQ(vel.x, 1.0f + 0.5e-3f * 10.0f);
  EXPECT_FLOAT_EQ(vel.z, 3.0f + 0.5e-3f * float(-kG));
  EXPECT_FLOAT_EQ(vel.w, 1010.0f + 0.5e-3f * 50.0f);
  EXPECT_EQ(pos.w, taitPressure(vel.w, p));
  const Vec4 half = pos;
  const float rhoHalf = vel.w;
  symplecticCorrect(pos, vel, mem, resHalf, 3, symplecticStage(dt, kSymplecticCorrector), p);
  // v^{n+1} = v^n + dt a^{n+1/2}: the predictor's kick of a^n is gone.
  EXPECT_FLOAT_EQ(vel.x, 1.0f);
  EXPECT_FLOAT_EQ(vel.y, 2.0f + 1e-3f * 20.0f);
  // r^{n+1} = r^{n+1/2} + dt/2 v^{n+1} = r^n + dt (v^n + v^{n+1}) / 2.
  EXPECT_FLOAT_EQ(pos.y, half.y + 0.5e-3f * vel.y);
  EXPECT_NEAR(pos.y, 0.2 + 1e-3 * (2.0 + 2.02) / 2, 1e-7);
  // rho^{n+1} = rho^n (2 - eps) / (2 + eps), eps = -(drho/dt)^{n+1/2} / rho^{n+1/2} dt.
  const double eps = 80.0 / rhoHalf * 1e-3;
  EXPECT_NEAR(vel.w, 1010.0 * (2 - eps) / (2 + eps), 1e-3);
}

TEST(Symplectic, TheDensityUpdateIsThePadeFormOfTheContinuityEquation) {
  // A uniform compression, div v = -D: drho/dt = D rho, rho(t) = rho0 exp(D t). With the rate of the
  // half step, eps = -D dt and the corrector's rho^n (2 - eps) / (2 + eps) is exp(D dt)'s (1, 1) Pade
  // approximant: the recurrence is followed to float rounding, and exp within x^3 / 12 a step.
  const SphParams p = params();
  const double D = 50.0;
  Vec4 pos{0, 0, 0, 0}, vel{0, 0, 0, kRho0}, mem{};
  double t = 0, pade = kRho0, gap = 0;
  for (int i = 0; i < 20; ++i) {
    const double dt = stepOf(i), x = D * double(float(dt));
    symplecticPredict(pos, vel, mem, Vec4{0, 0, float(kG), float(D) * vel.w}, 0,
                      symplecticStage(dt, kSymplecticPredictor), p);
    symplecticCorrect(pos, vel, mem, Vec4{0, 0, float(kG), float(D) * vel.w}, 0,
                      symplecticStage(dt, kSymplecticCorrector), p);
    pade *= (2 + x) / (2 - x);
    gap += x * x * x / 12;
    t += double(float(dt));
  }
  // The test can fail: the explicit midpoint rule rho^n + dt (drho/dt)^{n+1/2} parts from the Pade
  // form by about x^3 / 12 a step (1.2e-4 relative here), Euler's rho^n + dt (drho/dt)^n by x^2 / 2.
  ASSERT_GT(gap, 20 * 2e-6);
  EXPECT_NEAR(vel.w / pade, 1.0, 2e-6) << "t = " << t;
  EXPECT_NEAR(vel.w / (kRho0 * std::exp(D * t)), 1.0, 2 * gap) << "t = " << t;
  EXPECT_EQ(pos.z, 0.0f);  // gravity balanced: at rest
}

TEST(Symplectic, ABoundaryParticleStaysPutAndItsDensityAtOrAboveRho0) {
  const SphParams p = params();
  const std::uint32_t wall = makeCode(ParticleKind::Boundary, p.nFluid);  // the first boundary particle
  const Vec4 pos0{0.1f, 0.2f, 0.3f, 0};
  Vec4 pos = pos0, vel{0, 0, 0, kRho0}, mem{};
  const double dt = 1e-3;
  // A density rate that would pull it under rho0: kept at rho0, in both stages.
  symplecticPredict(pos, vel, mem, Vec4{5, 5, 5, -1000.0f}, wall, symplecticStage(dt, kSymplecticPredictor), p);
  EXPECT_EQ(vel.w, kRho0);
  symplecticCorrect(pos, vel, mem, Vec4{5, 5, 5, -1000.0f}, wall, symplecticStage(dt, kSymplecticCorrector), p);
  EXPECT_EQ(vel.w, kRho0);
  EXPECT_EQ(pos.x, pos0.x);
  EXPECT_EQ(pos.y, pos0.y);
  EXPECT_EQ(pos.z, pos0.z);
  EXPECT_EQ(vel.x, 0.0f);
  EXPECT_EQ(vel.z, 0.0f);
  // Compressed by the fluid: its density rises as the fluid's does.
  symplecticPredict(pos, vel, mem, Vec4{0, 0, 0, 2000.0f}, wall, symplecticStage(dt, kSymplecticPredictor), p);
  EXPECT_FLOAT_EQ(vel.w, kRho0 + 1.0f);
  symplecticCorrect(pos, vel, mem, Vec4{0, 0, 0, 2000.0f}, wall, symplecticStage(dt, kSymplecticCorrector), p);
  EXPECT_NEAR(vel.w, kRho0 * (2 + 2e-3 / 1.001) / (2 - 2e-3 / 1.001), 1e-3);
  EXPECT_EQ(pos.w, taitPressure(vel.w, p));
  EXPECT_EQ(pos.x, pos0.x);
  // A filler is left as it is.
  const SphParams q = p;
  Vec4 fp[1] = {{INFINITY, INFINITY, INFINITY, 0}}, fv[1] = {{0, 0, 0, 0}}, fm[1] = {{1, 2, 3, 4}};
  std::uint32_t fid[1] = {q.nReal + 7};
  const Vec4 res[1] = {{1, 1, 1, 1}};
  EXPECT_TRUE(symplecticCell(StateView{fp, fv, fid, fm}, res, 0, symplecticStage(dt, kSymplecticPredictor), q));
  EXPECT_EQ(fm[0].x, 1.0f);
  EXPECT_EQ(fv[0].w, 0.0f);
}

TEST(Symplectic, TheStagesAndTheFirstStepAreDualSphysicsOnes) {
  const SymplecticStage pre = symplecticStage(2e-3, kSymplecticPredictor);
  const SymplecticStage cor = symplecticStage(2e-3, kSymplecticCorrector);
  EXPECT_EQ(pre.dt, 2e-3f);
  EXPECT_EQ(pre.dtHalf, 1e-3f);
  EXPECT_EQ(pre.part, kSymplecticPredictor);
  EXPECT_EQ(cor.part, kSymplecticCorrector);
  // DtIni = kh / c0.
  EXPECT_DOUBLE_EQ(symplecticFirstStep(TimeStepRule{0.02, 40.0, 0.2, 1e-6}), 0.02 / 40.0);
}

// One particle thrown up in an open box (no walls), 300 steps of the variable step through the
// simulation: the step policy (first step kh / c0, then the smaller of the predictor's and the
// corrector's choices), the solver's two interactions and the CPU backend's stages.
TEST(Symplectic, AParticleThrownUpInARunFollowsTheParabola) {
  for (const char* search : {"grid", "uniform"}) {
    const Scene sc = parseScene(
        "[box]\nmin = [0.0, 0.0, 0.0]\nmax = [1.0, 1.0, 1.0]\n"
        "[[fluid]]\nmin = [0.45, 0.45, 0.0]\nmax = [0.5, 0.5, 0.05]\nvelocity = [0.2, -0.1, 2.0]\n"
        "[physics]\nspacing = 0.05\nintegrator = \"symplectic\"\n[boundary]\nfaces = []\n"
        "[grid]\nrelayout_check_every = 0\n",
        "<thrown particle>", {std::string("run.neighbors=") + search});
    SimulationOptions o;
    Simulation sim(sc, o);
    const HostState s0 = sim.fetch();
    ASSERT_EQ(s0.nReal, 1u);
    Vec4 r0{}, v0{};
    for (std::size_t c = 0; c < s0.size(); ++c)
      if (s0.id[c] == 0) r0 = s0.posp[c], v0 = s0.veld[c];
    double sumDt2 = 0;
    double last = 0;
    for (int i = 0; i < 300; ++i) {
      const double before = sim.time();
      sim.advance();
      const double dt = sim.time() - before;
      if (i == 0) EXPECT_DOUBLE_EQ(dt, sim.physics().kh / sim.physics().c0) << "DtIni";
      sumDt2 += dt * dt;
      last = dt;
    }
    EXPECT_LT(last, 0.5 * sim.physics().kh / sim.physics().c0);  // the CFL step after the first
    EXPECT_EQ(sim.timeSteps().eulerSteps, 0);
    const HostState s = sim.fetch();
    Vec4 r{}, v{};
    for (std::size_t c = 0; c < s.size(); ++c)
      if (s.id[c] == 0) r = s.posp[c], v = s.veld[c];
    const double t = sim.time(), tol = 3e-5;
    ASSERT_GT(0.25 * kG * sumDt2, 10 * tol);  // a first-order scheme would fail (as above)
    EXPECT_NEAR(r.x, r0.x + v0.x * t, tol) << search;
    EXPECT_NEAR(r.y, r0.y + v0.y * t, tol) << search;
    EXPECT_NEAR(r.z, r0.z + v0.z * t - 0.5 * kG * t * t, tol) << search;
    EXPECT_NEAR(v.z, v0.z - kG * t, 1e-4) << search;
    EXPECT_LT(v.z, 0.0f) << "it should be falling again";
  }
}

std::string sceneError(const std::vector<std::string>& sets) {
  try {
    defaultScene(sets);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(Symplectic, TheSceneKeyNamesItsValuesAndItsScope) {
  EXPECT_EQ(defaultScene().integrator, Integrator::Verlet);
  EXPECT_EQ(defaultScene({"physics.integrator=symplectic"}).integrator, Integrator::Symplectic);
  EXPECT_EQ(sceneError({"physics.integrator=leapfrog"}),
            "scene <default dam break>: physics.integrator must be one of verlet, symplectic; got \"leapfrog\"");
  EXPECT_EQ(sceneError({"physics.integrator=symplectic", "physics.verlet_steps=20"}),
            "scene <default dam break>: physics.verlet_steps applies to physics.integrator = \"verlet\" only (this "
            "scene has \"symplectic\")");
  EXPECT_NE(sceneError({"physics.model=mueller", "physics.integrator=verlet"})
                .find("physics.integrator applies to physics.model = \"wcsph\" only"),
            std::string::npos);
  EXPECT_EQ(nameOf(Integrator::Symplectic), std::string("symplectic"));
}

TEST(Symplectic, ItAndMdbcRunOnOneRankWithEitherExactSearch) {
  // No device needed: the refusals are decided before any backend is made, and no longer depend on
  // it (the CUDA backend runs the symplectic stages and mDBC: tests/gpu/test_gpu_symplectic.cpp,
  // test_gpu_mdbc.cpp). mDBC stays on one rank and says why.
  const Scene sym = defaultScene({"physics.integrator=symplectic"});
  const Scene mdbc = defaultScene({"boundary.model=mdbc", "physics.integrator=symplectic"});
  for (NeighbourSearch s : {NeighbourSearch::Grid, NeighbourSearch::Uniform}) {
    EXPECT_NO_THROW(refuseUnsupported(sym, 1, s));
    EXPECT_NO_THROW(refuseUnsupported(mdbc, 1, s));
  }
  EXPECT_NO_THROW(refuseUnsupported(sym, 2, NeighbourSearch::Grid));
  EXPECT_NO_THROW(refuseUnsupported(defaultScene(), 1, NeighbourSearch::Grid));
  try {
    refuseUnsupported(mdbc, 2, NeighbourSearch::Grid);
    ADD_FAILURE() << "no refusal of mDBC on 2 ranks";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("boundary.model = \"mdbc\" runs on one rank only"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace ngrid
