// Gathering over the fixed stencil of the neighbourhood grid, shared by the CPU loops and the CUDA
// kernels. Halo cells and interior cells go through the same function in the same stencil order.
#pragma once
#include <cstdint>

#include "hd.hpp"
#include "particle_state.hpp"
#include "sph_math.hpp"
#include "stencil.hpp"

namespace ngrid {

// Density and pressure of the particle in cell (i, j, k) of a grid `g`.
NGRID_HD void gatherDensityCell(ConstStateView src, StateView dst, GridDims g, const CellOffset* stencil,
                                int nStencil, int i, int j, int k, const SphParams& p) {
  const std::size_t c = g.index(i, j, k);
  Vec4 pi = src.posp[c];
  Vec4 vi = src.veld[c];
  const std::uint32_t id = src.id[c];
  if (!isFiller(id, p)) {
    DensityAccumulator acc;
    for (int s = 0; s < nStencil; ++s) {
      const int ii = i + stencil[s].di, jj = j + stencil[s].dj, kk = k + stencil[s].dk;
      if (ii < 0 || jj < 0 || kk < 0 || ii >= g.nx || jj >= g.ny || kk >= g.nz) continue;
      acc.add(pi, src.posp[g.index(ii, jj, kk)], p);
    }
    vi.w = acc.density(p);
    pi.w = pressureOf(vi.w, p);
  }
  dst.posp[c] = pi;
  dst.veld[c] = vi;
  dst.id[c] = id;
}

// Forces and integration of the particle in cell (i, j, k); returns false if its new state is not
// finite.
NGRID_HD bool gatherForcesCell(ConstStateView src, StateView dst, GridDims g, const CellOffset* stencil,
                               int nStencil, int i, int j, int k, const SphParams& p) {
  const std::size_t c = g.index(i, j, k);
  Vec4 pi = src.posp[c];
  Vec4 vi = src.veld[c];
  const std::uint32_t id = src.id[c];
  bool ok = true;
  if (!isFiller(id, p)) {
    ForceAccumulator acc;
    for (int s = 0; s < nStencil; ++s) {
      const int ii = i + stencil[s].di, jj = j + stencil[s].dj, kk = k + stencil[s].dk;
      if (ii < 0 || jj < 0 || kk < 0 || ii >= g.nx || jj >= g.ny || kk >= g.nz) continue;
      const std::size_t n = g.index(ii, jj, kk);
      acc.add(pi, vi, src.posp[n], src.veld[n], p);
    }
    integrateParticle(pi, vi, acc.ax, acc.ay, acc.az, p);
    ok = finite4(pi) && finite4(vi);
  }
  dst.posp[c] = pi;
  dst.veld[c] = vi;
  dst.id[c] = id;
  return ok;
}

}  // namespace ngrid
