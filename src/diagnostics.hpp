// Conserved and watched quantities of a state: mass, momentum, energy, density spread.
#pragma once
#include <array>

#include "kernels/host_state.hpp"
#include "kernels/sph_params.hpp"
#include "kernels/state_sums.hpp"
#include "scene.hpp"

namespace ngrid {

struct Diagnostics {
  double mass = 0;                       // kg
  std::array<double, 3> momentum{};      // kg m/s
  double kinetic = 0, potential = 0;     // J (potential relative to the box floor, -g . x)
  double densityMin = 0, densityMax = 0, densityMean = 0, densityStd = 0;  // kg/m^3
  std::array<double, 3> maxPosition{};   // m, of the fluid particles
  long long escaped = 0;                 // fluid particles beyond a wall face or inside a solid (WCSPH)
  // ... by the wall crossed (x-, x+, y-, y+, z-, z+, the solids: WallPlanes::crossedWall), and the
  // deepest of them past its wall's plane (m; 0 when none)
  std::array<long long, kEscapedWalls> escapedBy{};
  double escapeDepth = 0;
  long long excluded = 0;                // fluid particles excluded from the run (physics.density_out_min/_max)
  double total() const { return kinetic + potential; }
};

// Over the fluid particles (ids below p.nFluid): boundary particles are fixed and carry no energy.
// With a scene, also counts the fluid particles that crossed a boundary (beyond a face of the box
// that has a wall, or inside a solid block).
Diagnostics computeDiagnostics(const HostState& s, const SphParams& p, const Scene* scene = nullptr);

// The same from sums taken where the state lives (kernels/state_sums.hpp; Solver::stateSums), added
// over the ranks.
Diagnostics diagnosticsFromSums(const StateSums& sums, const SphParams& p);

// The name of Diagnostics::escapedBy's wall w: the face as the scene names it ("x-" .. "z+"), or "solids".
const char* escapedWallName(int w);

// The scene's walls as the sums test them (none without a scene, or for the Mueller model); false
// where they do not fit WallPlanes (more than kMaxWallSolids solids).
bool wallPlanesOf(const Scene* scene, WallPlanes& out);

}  // namespace ngrid
