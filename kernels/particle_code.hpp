// The particle code: the 32-bit word every cell carries beside its state (HostState::id, the
// backends' id arrays), which packs what the particle is with who it is, as DualSPHysics' `code`
// packs its type with its mk:
//
//   bit  31      excluded: the particle left the run (kernels/excluded.hpp)
//   bit  30      its kind (ParticleKind)
//   bits  0..29  its id: 0 .. nReal - 1 a particle of the scene; nReal and above a cell that holds
//                none (a void cell, src/void_cells.hpp, or a filler), whose kind bits are 0
//
// No new array: the kind travels with the id wherever a cell goes (sorts, halos, slab transfers,
// checkpoints). Nothing outside this header knows the layout; everything asks it through these
// functions, on the host and on the device alike.
#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>

#include "hd.hpp"
#include "sph_params.hpp"

namespace ngrid {

// What a particle is. The values are stored in checkpoints: append, never renumber. One bit holds
// them, so that a run keeps 2^30 ids (the 1024^3 runs of bench/README.md); a third kind (a moving
// wall, a floating solid) takes a second bit, kKindShift 29 and half the ids, and a checkpoint format.
enum class ParticleKind : std::uint32_t {
  Fluid = 0,
  Boundary = 1,  // a fixed wall or solid particle (DBC, mDBC)
};

namespace code_layout {
constexpr int kKindShift = 30;
constexpr std::uint32_t kKindMask = 1u << kKindShift;
constexpr std::uint32_t kExcludedBit = 1u << 31;
constexpr std::uint32_t kIdMask = (1u << kKindShift) - 1u;
}  // namespace code_layout

// How many ids a run can hold, 2^30 = 1,073,741,824: every cell of the global grid takes one
// (particles, void cells and fillers alike).
constexpr std::uint64_t kIdLimit = std::uint64_t(code_layout::kIdMask) + 1u;

NGRID_HD constexpr std::uint32_t makeCode(ParticleKind kind, std::uint32_t id) {
  return (std::uint32_t(kind) << code_layout::kKindShift) | (id & code_layout::kIdMask);
}
NGRID_HD constexpr ParticleKind kindOf(std::uint32_t code) {
  return ParticleKind((code & code_layout::kKindMask) >> code_layout::kKindShift);
}
NGRID_HD constexpr std::uint32_t idOf(std::uint32_t code) { return code & code_layout::kIdMask; }

NGRID_HD constexpr bool isExcluded(std::uint32_t code) { return (code & code_layout::kExcludedBit) != 0; }
// The same particle, out of the run.
NGRID_HD constexpr std::uint32_t excludedCode(std::uint32_t code) { return code | code_layout::kExcludedBit; }

// The code as the sorts break ties between equal keys (kernels/sort_keys.hpp): by id, excluded
// particles after every other cell; the kind takes no part, so the order is the ids' alone.
NGRID_HD constexpr std::uint32_t sortRank(std::uint32_t code) { return code & ~code_layout::kKindMask; }

// Whether the cell holds a particle of the scene, in the run or excluded from it: not a filler or a void.
NGRID_HD constexpr bool holdsParticle(std::uint32_t code, std::uint32_t nReal) { return idOf(code) < nReal; }
// Whether the cell holds a particle in the run: every physics test starts here.
NGRID_HD constexpr bool isActive(std::uint32_t code, std::uint32_t nReal) {
  return !isExcluded(code) && idOf(code) < nReal;
}
NGRID_HD constexpr bool isActiveKind(std::uint32_t code, std::uint32_t nReal, ParticleKind kind) {
  return isActive(code, nReal) && kindOf(code) == kind;
}

NGRID_HD bool isFluid(std::uint32_t code, const SphParams& p) { return isActiveKind(code, p.nReal, ParticleKind::Fluid); }
NGRID_HD bool isBoundary(std::uint32_t code, const SphParams& p) {
  return isActiveKind(code, p.nReal, ParticleKind::Boundary);
}
// A cell that takes no part in the physics: a filler, a void cell or an excluded particle.
NGRID_HD bool isFiller(std::uint32_t code, const SphParams& p) { return !isActive(code, p.nReal); }

// Host only: refuses `count` ids (particles, or cells of a grid) beyond the id range, naming what.
inline void requireIdsFit(std::uint64_t count, const std::string& what) {
  if (count > kIdLimit)
    throw std::length_error(what + ": " + std::to_string(count) + " ids exceed the id range (" +
                            std::to_string(kIdLimit) + ", 30 bits of the particle code, kernels/particle_code.hpp)");
}
// Host only: the code of particle `id` of `kind`, refused beyond the id range.
inline std::uint32_t checkedCode(ParticleKind kind, std::uint64_t id) {
  if (id >= kIdLimit) requireIdsFit(id + 1, "particle id " + std::to_string(id));
  return makeCode(kind, std::uint32_t(id));
}

}  // namespace ngrid
