#include "grid_layout.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include "kernels/cpu_kernels.hpp"
#include "kernels/sort_keys.hpp"

namespace ngrid {

GridDims gridDimsForExtents(std::size_t n, double lx, double ly, double lz, int minNz) {
  if (n == 0) throw std::invalid_argument("grid: no particles");
  const double geo = std::cbrt(std::max(lx, 1e-30) * std::max(ly, 1e-30) * std::max(lz, 1e-30));
  const double side = std::cbrt(double(n));
  auto dim = [&](double l) { return std::max(1.0, std::round(side * std::max(l, 1e-30) / geo)); };
  double nx = dim(lx), ny = dim(ly);
  // Keep at least minNz layers: shrink NX and NY together if the fluid is a thin sheet.
  while (nx * ny * minNz > double(n) && (nx > 1 || ny > 1)) {
    nx = std::max(1.0, std::floor(nx * 0.95));
    ny = std::max(1.0, std::floor(ny * 0.95));
  }
  GridDims d;
  d.nx = int(nx);
  d.ny = int(ny);
  d.nz = int((n + std::size_t(d.nx) * d.ny - 1) / (std::size_t(d.nx) * d.ny));
  return d;
}

std::vector<Vec4> samplePositions(const HostState& s, std::size_t stride) {
  std::vector<Vec4> out;
  for (std::size_t c = 0; c < s.size(); c += std::max<std::size_t>(1, stride))
    if (s.id[c] < s.nReal) out.push_back(s.posp[c]);
  return out;
}

void robustExtents(const std::vector<Vec4>& sample, std::size_t nReal, double out[3]) {
  std::vector<Vec4> real;
  for (const Vec4& p : sample)
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) real.push_back(p);
  if (real.empty()) throw std::invalid_argument("grid: no particles to measure");
  const std::size_t m = real.size();
  std::vector<float> v(m);
  for (int a = 0; a < 3; ++a) {
    for (std::size_t c = 0; c < m; ++c) v[c] = axisKey(real[c], a);
    const std::size_t lo = std::size_t(0.005 * double(m - 1)), hi = std::size_t(0.995 * double(m - 1));
    std::nth_element(v.begin(), v.begin() + lo, v.end());
    const float vlo = v[lo];
    std::nth_element(v.begin(), v.begin() + hi, v.end());
    const float vhi = v[hi];
    out[a] = hi > lo ? double(vhi - vlo) * double(m - 1) / double(hi - lo) : 0.0;
  }
  // Add one mean spacing so a lattice of n particles along an axis spans n spacings, not n - 1.
  const double n = double(std::max<std::size_t>(1, nReal));
  double sp = std::cbrt(std::max(out[0] * out[1] * out[2], 1e-30) / n);
  for (int it = 0; it < 4; ++it) sp = std::cbrt((out[0] + sp) * (out[1] + sp) * (out[2] + sp) / n);
  for (int a = 0; a < 3; ++a) out[a] += sp;
}

GridDims chooseGridDims(const HostState& s, int minNz) {
  double ext[3];
  robustExtents(samplePositions(s, 1), s.nReal, ext);
  return gridDimsForExtents(s.nReal, ext[0], ext[1], ext[2], minNz);
}

int placeInGrid(HostState& s, GridDims d) { return placeByKeys(s, d, false); }

int relayGrid(HostState& s, GridDims d) { return placeByKeys(s, d, true); }

int placeByKeys(HostState& s, GridDims d, bool gridKeys) {
  const std::uint32_t nReal = s.nReal;
  const std::size_t cells = d.cells();
  if (cells < nReal) throw std::invalid_argument("grid: " + dimsString(d) + " holds fewer cells than particles");
  // Keep the real particles only, in any order.
  std::vector<std::size_t> real;
  real.reserve(nReal);
  for (std::size_t c = 0; c < s.size(); ++c)
    if (s.id[c] < nReal) real.push_back(c);
  if (real.size() != nReal) throw std::logic_error("grid: particle count does not match nReal");

  HostState out;
  out.nReal = nReal;
  out.dims = d;
  out.resize(cells);
  const float inf = std::numeric_limits<float>::infinity();
  // World keys, or the particles' fractional positions in the old grid (which keep the shape that
  // the maintained grid has learned).
  std::vector<Vec4> keys;
  if (gridKeys) {
    const GridDims o = s.dims;
    keys.resize(s.size());
    for (std::size_t c = 0; c < s.size(); ++c) {
      const std::size_t i = c % o.nx, j = (c / o.nx) % o.ny, k = c / (std::size_t(o.nx) * o.ny);
      keys[c] = {float((i + 0.5) / o.nx), float((j + 0.5) / o.ny), float((k + 0.5) / o.nz), 0.0f};
    }
  }
  const Vec4* key = gridKeys ? keys.data() : s.posp.data();
  auto less = [&](int axis) {
    return [&, axis](std::size_t a, std::size_t b) {
      return keyLess(axisKey(key[a], axis), s.id[a], axisKey(key[b], axis), s.id[b]);
    };
  };
  // z into layers, y into rows, x along each row. Fillers (the tail) sort last on every key.
  std::sort(real.begin(), real.end(), less(2));
  const std::size_t layer = std::size_t(d.nx) * d.ny;
  for (std::size_t b = 0; b < real.size(); b += layer) {
    auto e = real.begin() + std::min(real.size(), b + layer);
    std::sort(real.begin() + b, e, less(1));
    for (std::size_t r = b; r < std::size_t(e - real.begin()); r += d.nx)
      std::sort(real.begin() + r, real.begin() + std::min<std::size_t>(e - real.begin(), r + d.nx), less(0));
  }
  for (std::size_t c = 0; c < cells; ++c) {
    if (c < real.size()) {
      out.posp[c] = s.posp[real[c]];
      out.veld[c] = s.veld[real[c]];
      out.id[c] = s.id[real[c]];
    } else {
      out.posp[c] = {inf, inf, inf, 0.0f};
      out.veld[c] = {0.0f, 0.0f, 0.0f, 0.0f};
      out.id[c] = nReal + std::uint32_t(c - real.size());
    }
  }
  int rounds = 0;
  const int cap = 10000;
  for (;;) {
    std::size_t moved = 0;
    for (int axis = 0; axis < 3; ++axis) moved += cpu::sortLines(out.view(), d, axis, 0, d.nz);
    ++rounds;
    if (moved == 0) break;
    if (rounds >= cap) throw std::runtime_error("grid: initial placement did not settle in " + std::to_string(cap) + " rounds");
  }
  s = std::move(out);
  return rounds;
}

bool gridShapeDrifted(GridDims cur, GridDims ideal, double tol) {
  auto off = [&](int a, int b) { return std::abs(double(a) - double(b)) > tol * double(std::max(a, b)); };
  return off(cur.nx, ideal.nx) || off(cur.ny, ideal.ny) || off(cur.nz, ideal.nz);
}

std::string dimsString(GridDims d) {
  return std::to_string(d.nx) + " x " + std::to_string(d.ny) + " x " + std::to_string(d.nz);
}

}  // namespace ngrid
