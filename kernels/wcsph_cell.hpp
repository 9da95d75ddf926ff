// The WCSPH interaction and integration of one cell, shared by both neighbour searches
// (neighbourhood grid, uniform-grid comparator) and both backends, over kernels/wcsph_math.hpp.
#pragma once
#include <cstddef>
#include <cstdint>

#include "excluded.hpp"
#include "mdbc_math.hpp"
#include "hd.hpp"
#include "particle_fields.hpp"
#include "ngrid_gather.hpp"
#include "particle_state.hpp"
#include "sph_math.hpp"
#include "uniform_gather.hpp"
#include "wcsph_math.hpp"

namespace ngrid {

// The end of one particle's interaction (va: its velocity and density, id: its id): its contributions
// to the time step's maxima into m, and its result (acceleration, density rate). Zero for a filler.
NGRID_HD Vec4 finishInteraction(const WcsphAccumulator& acc, const Vec4& va, std::uint32_t id, const SphParams& p,
                                StepMaxima& m) {
  if (isFluid(id, p))
    m.fluid(acc.ax * acc.ax + acc.ay * acc.ay + acc.az * acc.az, va.x * va.x + va.y * va.y + va.z * va.z);
  m.pair(acc.visc);
  return interactionResult(acc);
}

// The interaction of the particle in cell c of src with the neighbours that neighbours(pi, visit)
// lists (visit(n) for each cell n, in order): its result (acceleration, density rate) into res[c],
// its contributions to the time step's maxima into m. A filler gets a zero result.
template <class Neighbours>
NGRID_HD void interactionCell(ConstStateView src, Vec4* res, std::size_t c, const SphParams& p, StepMaxima& m,
                              Neighbours&& neighbours) {
  const Vec4 pa = src.posp[c], va = src.veld[c];
  const std::uint32_t id = src.id[c];
  WcsphAccumulator acc;
  if (isFluid(id, p))
    neighbours(pa, [&](std::size_t n) { acc.addFluid(pa, va, src.posp[n], src.veld[n], src.id[n], p); });
  else if (isBoundary(id, p))
    neighbours(pa, [&](std::size_t n) { acc.addBoundary(pa, va, src.posp[n], src.veld[n], src.id[n], p); });
  res[c] = finishInteraction(acc, va, id, p, m);
}

// One Verlet (or Euler) step of the particle in cell c, in place; returns false if its new state is
// not finite. Fillers stay as they are; a fluid particle whose new density is out of range keeps the
// state it had and is excluded (its id marked).
// noPen: mDBC's penetration control, each cell's shift (kernels/mdbc_math.hpp), or null.
NGRID_HD bool integrateCell(StateView s, const Vec4* res, std::size_t c, const VerletStep& step, const SphParams& p,
                            const Vec4* noPen = nullptr) {
  const std::uint32_t id = s.id[c];
  if (isFiller(id, p)) return true;
  Vec4 pos = s.posp[c], vel = s.veld[c], prev = s.prev[c];
  const Vec4 posN = pos, velN = vel;
  verletParticle(pos, vel, prev, res[c], id, step, p);
  if (noPen && isFluid(id, p)) applyNoPenetration(pos, vel, posN, velN, noPen[c], step.dt);
  if (isFluid(id, p) && densityOut(stateDensity(vel), p)) {
    s.id[c] = excludedCode(id);
    return true;
  }
  s.posp[c] = pos;
  s.veld[c] = vel;
  s.prev[c] = prev;
  return finite4(pos) && finite4(vel);
}

// The cell (i, j, k) of a neighbourhood grid over its stencil.
NGRID_HD void gatherInteractionCell(ConstStateView src, Vec4* res, GridDims g, const CellOffset* stencil, int nStencil,
                                    int i, int j, int k, const SphParams& p, StepMaxima& m) {
  interactionCell(src, res, g.index(i, j, k), p, m,
                  [&](const Vec4&, auto&& visit) { forEachStencilCell(g, stencil, nStencil, i, j, k, visit); });
}

// Cell c of the comparator's cell-sorted particles over the 27 cells around it.
NGRID_HD void uniformInteractionCell(ConstStateView src, Vec4* res, const UniformGridSpec& u,
                                     const std::uint32_t* cellStart, const std::uint32_t* cellEnd, std::size_t c,
                                     const SphParams& p, StepMaxima& m) {
  interactionCell(src, res, c, p, m, [&](const Vec4& pa, auto&& visit) {
    forEachUniformNeighbour(u, cellStart, cellEnd, pa, [&](std::uint32_t n) { visit(std::size_t(n)); });
  });
}

}  // namespace ngrid
