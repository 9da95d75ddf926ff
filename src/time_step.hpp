// WCSPH's time step (physics.model = "wcsph"): the variable step of DualSPHysics' DtVariable from
// the interaction's maxima, its floor, and the integrators' coefficients for the step.
#pragma once
#include "kernels/symplectic_math.hpp"
#include "kernels/wcsph_math.hpp"

namespace ngrid {

// The time step's choice, for summary.json: the last step and the extremes over the run.
struct TimeStepStats {
  double last = 0, min = 0, max = 0;  // s
  long long atFloor = 0;              // steps raised to the floor dt_min (DualSPHysics' DtModif)
  long long eulerSteps = 0;          // verlet
  void record(double dt);
};

// What the variable step depends on besides the maxima.
struct TimeStepRule {
  double kh = 0;     // the smoothing length, m
  double c0 = 0;     // the sound speed, m/s
  double cfl = 0;    // the CFL number
  double dtMin = 0;  // the floor, s
};

// Monaghan and Kos (1999), as DualSPHysics' DtVariable: cfl min(sqrt(kh / |a|max),
// kh / (max(c0, 10 |v|max) + kh max_ab v_ab.r_ab / (r_ab^2 + eta^2))), before the floor. Not finite
// (or not positive) when the maxima are not: the caller names the step.
double variableTimeStep(const StepMaxima& m, const TimeStepRule& r);

// The Verlet step's coefficients for dt: an Euler step (v^{n+1} = v^n + dt a) or a Verlet step
// (from v^{n-1}, 2 dt).
VerletStep verletCoefficients(double dt, bool euler);

// The symplectic scheme's first step, before any interaction has chosen one: DualSPHysics' DtIni,
// kh / c0 (the fixed step instead where physics.dt sets one).
double symplecticFirstStep(const TimeStepRule& r);

// The coefficients of one stage (kSymplecticPredictor or kSymplecticCorrector) of a symplectic step
// of dt.
SymplecticStage symplecticStage(double dt, int part);

}  // namespace ngrid
