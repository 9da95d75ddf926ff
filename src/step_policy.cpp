#include "step_policy.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

namespace ngrid {
namespace {

// Mueller's graphics SPH: a fixed step the solver takes by itself.
class MuellerStep final : public StepPolicy {
 public:
  explicit MuellerStep(double dt) : dt_(dt) {}
  double advance(Solver& solver, const Comm&, RunPoint&) override {
    solver.step();
    return dt_;
  }
  const TimeStepStats& timeSteps() const override { return stats_; }

 private:
  double dt_;
  TimeStepStats stats_;
};

// WCSPH's step from an interaction's maxima (the same on every rank): the fixed physics.dt, or the
// variable step (DualSPHysics' DtVariable) raised to its floor.
class StepChoice {
 public:
  StepChoice(const Scene& scene, const DerivedPhysics& phys)
      : fixedDt_(scene.dt), rule_{phys.kh, phys.c0, scene.cfl, phys.dtMin} {}

  // The step this rank's maxima allow, reduced over the ranks; *floored says whether it was raised
  // to the floor.
  double operator()(const StepMaxima& mine, const Comm& comm, const RunPoint& at, bool* floored) const {
    *floored = false;
    const std::array<float, 3> m = maxOverRanks(comm, std::array<float, 3>{mine.aceMax2, mine.viscMax, mine.velMax2});
    if (fixedDt_ > 0) return fixedDt_;
    const double dt = variableTimeStep({m[0], m[1], m[2]}, rule_);
    if (!std::isfinite(dt) || !(dt > 0)) {
      std::ostringstream os;
      os << "the time step is not finite at step " << at.step << " (t = " << at.time << " s): |a|max^2 = " << m[0]
         << ", viscous term " << m[1] << ", |v|max^2 = " << m[2];
      throw NonFiniteState(os.str());
    }
    if (dt < rule_.dtMin) {
      *floored = true;
      return rule_.dtMin;
    }
    return dt;
  }
  double fixedDt() const { return fixedDt_; }
  const TimeStepRule& rule() const { return rule_; }

 private:
  double fixedDt_;  // > 0: a fixed step (physics.dt)
  TimeStepRule rule_;
};

// WCSPH, physics.integrator = "verlet": the interaction, the step its maxima allow, the Verlet
// integration with an Euler step every verlet_steps (DualSPHysics' ComputeStep_Ver, ComputeVerlet).
class WcsphVerletStep final : public StepPolicy {
 public:
  WcsphVerletStep(const Scene& scene, const DerivedPhysics& phys) : choose_(scene, phys), verletSteps_(scene.verletSteps) {}

  double advance(Solver& solver, const Comm& comm, RunPoint& at) override {
    bool floored = false;
    const double dt = choose_(solver.interact(), comm, at, &floored);
    if (floored) ++stats_.atFloor;
    stats_.record(dt);
    const bool euler = ++at.verletStep >= verletSteps_;
    if (euler) {
      at.verletStep = 0;
      ++stats_.eulerSteps;
    }
    solver.integrate(verletCoefficients(dt, euler));
    return dt;
  }
  const TimeStepStats& timeSteps() const override { return stats_; }

 private:
  StepChoice choose_;
  int verletSteps_;
  TimeStepStats stats_;
};

// WCSPH, physics.integrator = "symplectic": DualSPHysics' ComputeStep_Sym. The step takes the dt its
// predecessor chose (SymplecticDtPre; DtIni, kh / c0, for the first); the predictor's interaction at
// n and the corrector's at n + 1/2 each choose a step from their maxima (DtVariable), and the next
// step takes the smaller. mDBC sets its boundary densities from the ghost nodes before the predictor
// only (MdbcBoundCorrection: for slip mode Vel0 not before the corrector).
class WcsphSymplecticStep final : public StepPolicy {
 public:
  WcsphSymplecticStep(const Scene& scene, const DerivedPhysics& phys) : choose_(scene, phys) {}

  double advance(Solver& solver, const Comm& comm, RunPoint& at) override {
    double dt = at.symplecticDt;
    if (!(dt > 0)) dt = choose_.fixedDt() > 0 ? choose_.fixedDt() : symplecticFirstStep(choose_.rule());
    bool flooredP = false, flooredC = false;
    solver.setMdbcCorrection(true);
    const double dtP = choose_(solver.interact(), comm, at, &flooredP);
    solver.integrateSymplectic(symplecticStage(dt, kSymplecticPredictor));  // ComputeSymplecticPre
    solver.setMdbcCorrection(false);
    const double dtC = choose_(solver.interact(), comm, at, &flooredC);
    solver.integrateSymplectic(symplecticStage(dt, kSymplecticCorrector));  // ComputeSymplecticCorr
    solver.setMdbcCorrection(true);
    at.symplecticDt = std::min(dtP, dtC);
    if (flooredP || flooredC) ++stats_.atFloor;
    stats_.record(dt);
    return dt;
  }
  const TimeStepStats& timeSteps() const override { return stats_; }

 private:
  StepChoice choose_;
  TimeStepStats stats_;
};

}  // namespace

std::unique_ptr<StepPolicy> stepPolicyFor(const Scene& scene, const DerivedPhysics& phys) {
  if (!phys.wcsph) return std::make_unique<MuellerStep>(phys.dt);
  if (scene.integrator == Integrator::Symplectic) return std::make_unique<WcsphSymplecticStep>(scene, phys);
  return std::make_unique<WcsphVerletStep>(scene, phys);
}

}  // namespace ngrid
