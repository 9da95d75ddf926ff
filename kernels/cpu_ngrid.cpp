#include <omp.h>

#include <algorithm>
#include <vector>

#include "cpu_kernels.hpp"
#include "ngrid_gather.hpp"
#include "symplectic_math.hpp"
#include "wcsph_cell.hpp"
#include "sort_keys.hpp"

namespace ngrid::cpu {

int threadCount() { return omp_get_max_threads(); }

namespace {

// Insertion sort of one strided line: fast on nearly sorted lines, which is the common case.
bool sortLine(StateView s, std::size_t base, std::size_t stride, int n, int axis) {
  bool sorted = true;
  for (int t = 1; t < n && sorted; ++t) {
    const std::size_t a = base + stride * (t - 1), b = base + stride * t;
    if (keyLess(axisKey(s.posp[b], axis), s.id[b], axisKey(s.posp[a], axis), s.id[a])) sorted = false;
  }
  if (sorted) return false;
  for (int t = 1; t < n; ++t) {
    const std::size_t ct = base + stride * t;
    const Vec4 p = s.posp[ct], v = s.veld[ct], m = s.prev ? s.prev[ct] : Vec4{};
    const std::uint32_t id = s.id[ct];
    const float key = axisKey(p, axis);
    int u = t;
    while (u > 0) {
      const std::size_t prev = base + stride * (u - 1);
      if (!keyLess(key, id, axisKey(s.posp[prev], axis), s.id[prev])) break;
      const std::size_t cur = base + stride * u;
      s.posp[cur] = s.posp[prev];
      s.veld[cur] = s.veld[prev];
      s.id[cur] = s.id[prev];
      if (s.prev) s.prev[cur] = s.prev[prev];
      --u;
    }
    const std::size_t dst = base + stride * u;
    s.posp[dst] = p;
    s.veld[dst] = v;
    s.id[dst] = id;
    if (s.prev) s.prev[dst] = m;
  }
  return true;
}

}  // namespace

std::size_t sortLines(StateView s, GridDims g, int axis, int k0, int k1) {
  const std::size_t layer = std::size_t(g.nx) * g.ny;
  long long moved = 0;
  if (axis == 0) {
    const long long rows = (long long)g.ny * (k1 - k0);
#pragma omp parallel for schedule(static) reduction(+ : moved)
    for (long long r = 0; r < rows; ++r) {
      const int j = int(r % g.ny), k = k0 + int(r / g.ny);
      moved += sortLine(s, g.index(0, j, k), 1, g.nx, 0);
    }
  } else if (axis == 1) {
    const long long cols = (long long)g.nx * (k1 - k0);
#pragma omp parallel for schedule(static) reduction(+ : moved)
    for (long long c = 0; c < cols; ++c) {
      const int i = int(c % g.nx), k = k0 + int(c / g.nx);
      moved += sortLine(s, g.index(i, 0, k), g.nx, g.ny, 1);
    }
  } else {
    const long long pillars = (long long)layer;
#pragma omp parallel for schedule(static) reduction(+ : moved)
    for (long long c = 0; c < pillars; ++c) moved += sortLine(s, std::size_t(c) + layer * k0, layer, k1 - k0, 2);
  }
  return std::size_t(moved);
}

void density(ConstStateView src, StateView dst, GridDims g, const CellOffset* stencil, int nStencil, int k0, int k1,
             const SphParams& p) {
  const long long rows = (long long)g.ny * (k1 - k0);
#pragma omp parallel for schedule(static)
  for (long long r = 0; r < rows; ++r) {
    const int j = int(r % g.ny), k = k0 + int(r / g.ny);
    for (int i = 0; i < g.nx; ++i) gatherDensityCell(src, dst, g, stencil, nStencil, i, j, k, p);
  }
}

long long forces(ConstStateView src, StateView dst, GridDims g, const CellOffset* stencil, int nStencil, int k0,
                 int k1, const SphParams& p) {
  const long long rows = (long long)g.ny * (k1 - k0);
  long long bad = -1;
#pragma omp parallel for schedule(static) reduction(max : bad)
  for (long long r = 0; r < rows; ++r) {
    const int j = int(r % g.ny), k = k0 + int(r / g.ny);
    for (int i = 0; i < g.nx; ++i)
      if (!gatherForcesCell(src, dst, g, stencil, nStencil, i, j, k, p)) {
        bad = std::max(bad, (long long)g.index(i, j, k));
      }
  }
  return bad;
}

StepMaxima interact(ConstStateView src, Vec4* res, GridDims g, const CellOffset* stencil, int nStencil, int k0,
                    int k1, const SphParams& p) {
  const long long rows = (long long)g.ny * (k1 - k0);
  float ace = 0, visc = 0, vel = 0;
#pragma omp parallel for schedule(static) reduction(max : ace, visc, vel)
  for (long long r = 0; r < rows; ++r) {
    const int j = int(r % g.ny), k = k0 + int(r / g.ny);
    StepMaxima m;
    for (int i = 0; i < g.nx; ++i) gatherInteractionCell(src, res, g, stencil, nStencil, i, j, k, p, m);
    ace = std::max(ace, m.aceMax2);
    visc = std::max(visc, m.viscMax);
    vel = std::max(vel, m.velMax2);
  }
  return {ace, visc, vel};
}

long long integrate(StateView s, const Vec4* res, std::size_t c0, std::size_t c1, const VerletStep& step,
                    const SphParams& p, const Vec4* noPen) {
  long long bad = -1;
#pragma omp parallel for schedule(static) reduction(max : bad)
  for (long long c = (long long)c0; c < (long long)c1; ++c)
    if (!integrateCell(s, res, std::size_t(c), step, p, noPen)) bad = std::max(bad, c);
  return bad;
}

long long integrateSymplectic(StateView s, const Vec4* res, std::size_t c0, std::size_t c1,
                              const SymplecticStage& stage, const SphParams& p, const Vec4* noPen) {
  long long bad = -1;
#pragma omp parallel for schedule(static) reduction(max : bad)
  for (long long c = (long long)c0; c < (long long)c1; ++c)
    if (!symplecticCell(s, res, std::size_t(c), stage, p, noPen)) bad = std::max(bad, c);
  return bad;
}

std::vector<double> probeSums(ConstStateView s, std::size_t c0, std::size_t c1, const std::vector<ProbePoint>& probes,
                              const SphParams& p) {
  std::vector<double> sums(2 * probes.size(), 0.0);
  // One probe a thread, its cells in order: the same sums on any thread count.
#pragma omp parallel for schedule(dynamic, 1)
  for (long long qq = 0; qq < (long long)probes.size(); ++qq) {
    const std::size_t q = std::size_t(qq);
    double s0 = 0, s1 = 0;
    for (std::size_t c = c0; c < c1; ++c) addToProbe(probes[q], s.posp[c], s.veld[c], s.id[c], p, s0, s1);
    sums[2 * q] = s0;
    sums[2 * q + 1] = s1;
  }
  return sums;
}

}  // namespace ngrid::cpu
