// The update of one particle, shared by both neighbour searches (neighbourhood grid, uniform-grid
// comparator) and both backends: a filler is copied unchanged; a real particle sums its neighbours
// and is finished (density and pressure, or integration); the cell is written to the other buffer.
#pragma once
#include <cstddef>
#include <cstdint>

#include "hd.hpp"
#include "particle_fields.hpp"
#include "particle_state.hpp"
#include "sph_math.hpp"

namespace ngrid {

// Density and pressure from the finished sum.
NGRID_HD void finishDensity(const DensityAccumulator& acc, Vec4& pi, Vec4& vi, const SphParams& p) {
  stateDensity(vi) = acc.density(p);
  statePressure(pi) = pressureOf(stateDensity(vi), p);
}

// Integration with the summed acceleration; returns whether the new state is finite.
NGRID_HD bool finishForces(const ForceAccumulator& acc, Vec4& pi, Vec4& vi, const SphParams& p) {
  integrateParticle(pi, vi, acc.ax, acc.ay, acc.az, p);
  return finite4(pi) && finite4(vi);
}

NGRID_HD void writeCell(StateView dst, std::size_t c, const Vec4& pi, const Vec4& vi, std::uint32_t id) {
  dst.posp[c] = pi;
  dst.veld[c] = vi;
  dst.id[c] = id;
}

// The particle in cell c of src, into cell c of dst: a filler unchanged, a real particle through
// update(pi, vi), which returns whether its new state is finite (as this does).
template <class Update>
NGRID_HD bool updateCell(ConstStateView src, StateView dst, std::size_t c, const SphParams& p, Update&& update) {
  Vec4 pi = src.posp[c];
  Vec4 vi = src.veld[c];
  const std::uint32_t id = src.id[c];
  bool ok = true;
  if (!isFiller(id, p)) ok = update(pi, vi);
  writeCell(dst, c, pi, vi, id);
  return ok;
}

// Density and pressure of the particle in cell c of src, into cell c of dst. neighbours(pi, visit)
// calls visit(n) for every cell n of src whose particle the sum takes, in order.
template <class Neighbours>
NGRID_HD void densityCell(ConstStateView src, StateView dst, std::size_t c, const SphParams& p,
                          Neighbours&& neighbours) {
  updateCell(src, dst, c, p, [&](Vec4& pi, Vec4& vi) {
    DensityAccumulator acc;
    neighbours(pi, [&](std::size_t n) { acc.add(pi, src.posp[n], p); });
    finishDensity(acc, pi, vi, p);
    return true;
  });
}

// Forces and integration of the particle in cell c of src, into cell c of dst (neighbours as for
// densityCell); returns false if its new state is not finite.
template <class Neighbours>
NGRID_HD bool forcesCell(ConstStateView src, StateView dst, std::size_t c, const SphParams& p,
                         Neighbours&& neighbours) {
  return updateCell(src, dst, c, p, [&](Vec4& pi, Vec4& vi) {
    ForceAccumulator acc;
    neighbours(pi, [&](std::size_t n) { acc.add(pi, vi, src.posp[n], src.veld[n], p); });
    return finishForces(acc, pi, vi, p);
  });
}

}  // namespace ngrid
