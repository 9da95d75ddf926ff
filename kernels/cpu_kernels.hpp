// CPU launchers (OpenMP loops) over the shared per-particle math. Results do not depend on the
// thread count: every particle's sums run in stencil order and nothing scatters.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "particle_state.hpp"
#include "sph_params.hpp"
#include "stencil.hpp"
#include "uniform_gather.hpp"
#include "probe_math.hpp"
#include "symplectic_math.hpp"
#include "wcsph_math.hpp"

namespace ngrid::cpu {

// Sorts, in place, every line along `axis` (0: X rows, 1: Y columns, 2: Z pillars) by (key, id).
// For X and Y the lines of layers [k0, k1) are sorted; for Z each pillar over layers [k0, k1).
// Returns the number of lines that were not already sorted.
std::size_t sortLines(StateView s, GridDims g, int axis, int k0, int k1);

// Density and pressure, src -> dst, for the cells of layers [k0, k1).
void density(ConstStateView src, StateView dst, GridDims g, const CellOffset* stencil, int nStencil, int k0, int k1,
             const SphParams& p);

// Forces and integration, src -> dst, for the cells of layers [k0, k1). Returns the first cell whose
// new state is not finite, or -1.
long long forces(ConstStateView src, StateView dst, GridDims g, const CellOffset* stencil, int nStencil, int k0,
                 int k1, const SphParams& p);

// WCSPH: the interaction of the cells of layers [k0, k1) of src over the stencil, into res (per
// cell: acceleration, density rate); returns the maxima of the time step over those cells.
StepMaxima interact(ConstStateView src, Vec4* res, GridDims g, const CellOffset* stencil, int nStencil, int k0,
                    int k1, const SphParams& p);
// WCSPH: one step of cells [c0, c1) of s (which carries the Verlet memory in prev), in place; returns
// the first cell whose new state is not finite, or -1. Both searches use it. noPen: mDBC's penetration
// control, a shift per cell (kernels/mdbc_math.hpp), or null.
long long integrate(StateView s, const Vec4* res, std::size_t c0, std::size_t c1, const VerletStep& step,
                    const SphParams& p, const Vec4* noPen = nullptr);
// WCSPH, physics.integrator = "symplectic": one stage (predictor or corrector) of cells [c0, c1) of s
// (its memory in prev), in place (kernels/symplectic_math.hpp); returns as integrate does.
long long integrateSymplectic(StateView s, const Vec4* res, std::size_t c0, std::size_t c1,
                              const SymplecticStage& stage, const SphParams& p, const Vec4* noPen = nullptr);

// Probes: the two sums of every probe over cells [c0, c1) of s (kernels/probe_math.hpp).
std::vector<double> probeSums(ConstStateView s, std::size_t c0, std::size_t c1, const std::vector<ProbePoint>& probes,
                              const SphParams& p);

// The comparator: counting sort of n particles by uniform cell, src -> dst, and cell start/end.
void uniformBuild(ConstStateView src, StateView dst, std::size_t n, const UniformGridSpec& u, std::uint32_t* cellStart,
                  std::uint32_t* cellEnd, std::uint32_t* scratchCell);
void uniformDensity(ConstStateView src, StateView dst, std::size_t n, const UniformGridSpec& u,
                    const std::uint32_t* cellStart, const std::uint32_t* cellEnd, const SphParams& p);
long long uniformForces(ConstStateView src, StateView dst, std::size_t n, const UniformGridSpec& u,
                        const std::uint32_t* cellStart, const std::uint32_t* cellEnd, const SphParams& p);
StepMaxima uniformInteract(ConstStateView src, Vec4* res, std::size_t n, const UniformGridSpec& u,
                           const std::uint32_t* cellStart, const std::uint32_t* cellEnd, const SphParams& p);

int threadCount();

}  // namespace ngrid::cpu
