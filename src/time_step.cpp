#include "time_step.hpp"

#include <algorithm>
#include <cmath>

namespace ngrid {

void TimeStepStats::record(double dt) {
  if (min == 0 || dt < min) min = dt;
  if (dt > max) max = dt;
  last = dt;
}

double variableTimeStep(const StepMaxima& m, const TimeStepRule& r) {
  const double ace = std::sqrt(double(m.aceMax2));
  const double dtForce = ace > 0 ? std::sqrt(r.kh / ace) : INFINITY;
  const double dtCourant = r.kh / (std::max(r.c0, 10.0 * std::sqrt(double(m.velMax2))) + r.kh * double(m.viscMax));
  return r.cfl * std::min(dtForce, dtCourant);
}

VerletStep verletCoefficients(double dt, bool euler) {
  VerletStep vs;
  vs.dt = float(dt);
  vs.dtHalf2 = float(0.5 * dt * dt);
  vs.euler = euler ? 1 : 0;
  vs.dtRate = float(euler ? dt : 2.0 * dt);
  return vs;
}

double symplecticFirstStep(const TimeStepRule& r) { return r.kh / r.c0; }

SymplecticStage symplecticStage(double dt, int part) {
  SymplecticStage s;
  s.dt = float(dt);
  s.dtHalf = float(0.5 * dt);
  s.part = part;
  return s;
}

}  // namespace ngrid
