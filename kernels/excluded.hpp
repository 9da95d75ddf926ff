// Particles excluded from the simulation (physics.density_out_min / _max): DualSPHysics' RhopOut
// (its default [700, 1300] kg/m^3), which takes out of the run every fluid particle whose density
// leaves the range, where a WCSPH state has broken down locally (a pair of particles run together, a
// cavity under tension) and would otherwise blow up the whole run within a few steps.
//
// An excluded particle keeps its cell, its state as it was when it left, and its code marked
// excluded (excludedCode, kernels/particle_code.hpp). Every test of the physics (isFluid, isBoundary,
// isFiller: kernels/particle_code.hpp) then treats it as a filler: it interacts with nothing, moves no
// more and drops out of the sums, probes and snapshots. The grid's re-layouts and the comparator's
// state keep it (holdsParticle), so that the ids stay each once, the checkpoint carries it and a
// restart goes on bit for bit.
#pragma once
#include <cstdint>

#include "hd.hpp"
#include "particle_code.hpp"
#include "sph_params.hpp"

namespace ngrid {

// Whether a fluid particle of density rho leaves the scene's range (physics.density_out_min / _max):
// then the integration excludes it. A density that is not a number leaves it too.
NGRID_HD bool densityOut(float rho, const SphParams& p) {
  return p.rhoOutMax > 0.0f && !(rho >= p.rhoOutMin && rho <= p.rhoOutMax);
}

}  // namespace ngrid
