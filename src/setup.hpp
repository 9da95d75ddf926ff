// Scene set-up: fills the fluid blocks with particles on a lattice (and, for WCSPH, the box's walls
// and the solid blocks with fixed boundary particles), in a hydrostatic start, and the SPH parameters.
#pragma once
#include "kernels/host_state.hpp"
#include "kernels/sph_params.hpp"
#include "scene.hpp"

namespace ngrid {

struct ParticleCounts {
  std::size_t fluid = 0, boundary = 0;
  std::size_t total() const { return fluid + boundary; }
};

// How many particles the scene makes, checked in overflow-safe arithmetic before any loop or
// allocation: bounds in double (exact for the walls and the solids' shells, and for the fluid when
// there is no solid) refuse a lattice surely beyond `maxParticles` or beyond the id range (kIdLimit,
// kernels/particle_code.hpp); the exact count is then checked against both again.
ParticleCounts countParticles(const Scene& s, const DerivedPhysics& d, std::size_t maxParticles);

// Fluid particles at lattice points min + (i + 1/2) spacing of every fluid block (none within half a
// spacing of a solid), ids 0 .. nFluid - 1 in fill order, of kind ParticleKind::Fluid; then, for
// WCSPH, the boundary particles (ParticleKind::Boundary, the ids after) of
// the walls (layers at box.min - (l + 1/2) spacing and box.max + (l + 1/2) spacing, l < layers, on
// the faces in boundary.faces) and of the solids (their lattice, the layers nearest each face).
// WCSPH starts hydrostatic: a fluid particle at depth H_block - z has p = rho0 g (H - z) and the
// density that Tait gives it; a boundary particle under or beside a block the same (at least rho0).
// The Verlet memory (prev) starts equal to the state. Throws if the count exceeds `maxParticles`
// (naming how many would fit), if a solid leaves no fluid, or if the fluid blocks hold no point.
HostState fillScene(const Scene& s, const DerivedPhysics& d, std::size_t maxParticles);

SphParams makeSphParams(const Scene& s, const DerivedPhysics& d, std::uint32_t nReal, std::uint32_t nFluid);

// Host memory available to this process, in bytes (MemAvailable).
std::size_t availableHostMemory();

}  // namespace ngrid
