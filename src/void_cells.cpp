#include "void_cells.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace ngrid {
namespace {

bool hasFace(const Scene& s, const std::string& face) {
  return std::find(s.boundaryFaces.begin(), s.boundaryFaces.end(), face) != s.boundaryFaces.end();
}

}  // namespace

SiteLattice siteLattice(const Scene& s, const DerivedPhysics& d) {
  static const char* lower[3] = {"x-", "y-", "z-"};
  static const char* upper[3] = {"x+", "y+", "z+"};
  SiteLattice l;
  l.dp = s.spacing;
  for (int a = 0; a < 3; ++a) {
    const long long inner = (long long)std::floor((s.boxMax[a] - s.boxMin[a]) / s.spacing + 0.5);  // as setup.cpp
    const int below = hasFace(s, lower[a]) ? d.boundaryLayers : 0, above = hasFace(s, upper[a]) ? d.boundaryLayers : 0;
    l.origin[a] = s.boxMin[a] - below * s.spacing;
    l.n[a] = inner + below + above;
  }
  return l;
}

std::size_t fillVoids(HostState& s, const SiteLattice& l) {
  std::vector<char> taken(l.sites(), 0);
  HostState out;
  out.shapeLike(s);
  out.dims = GridDims{};
  auto site = [&](const Vec4& p, std::size_t& index) {
    const double x[3] = {p.x, p.y, p.z};
    long long q[3];
    for (int a = 0; a < 3; ++a) {
      q[a] = (long long)std::floor((x[a] - l.origin[a]) / l.dp);
      if (!(q[a] >= 0 && q[a] < l.n[a])) return false;  // outside the tank (a splash), or not finite
    }
    index = std::size_t(q[0]) + std::size_t(l.n[0]) * (std::size_t(q[1]) + std::size_t(l.n[1]) * std::size_t(q[2]));
    return true;
  };
  for (std::size_t c = 0; c < s.size(); ++c) {
    if (!holdsParticle(s.id[c], s.nReal)) continue;  // the old voids and the fillers (excluded particles stay)
    out.pushCell(s, c);
    std::size_t i;
    if (site(s.posp[c], i)) taken[i] = 1;
  }
  std::size_t voids = 0;
  std::uint32_t id = s.nReal;
  for (long long k = 0; k < l.n[2]; ++k)
    for (long long j = 0; j < l.n[1]; ++j)
      for (long long i = 0; i < l.n[0]; ++i) {
        const std::size_t q = std::size_t(i) + std::size_t(l.n[0]) * (std::size_t(j) + std::size_t(l.n[1]) * std::size_t(k));
        if (taken[q]) continue;
        out.posp.push_back({float(l.origin[0] + (double(i) + 0.5) * l.dp), float(l.origin[1] + (double(j) + 0.5) * l.dp),
                            float(l.origin[2] + (double(k) + 0.5) * l.dp), 0.0f});
        out.veld.push_back({0.0f, 0.0f, 0.0f, 0.0f});
        out.id.push_back(id++);
        if (out.withPrev) out.prev.push_back({0.0f, 0.0f, 0.0f, 0.0f});
        ++voids;
      }
  if (std::size_t(id) < s.nReal + voids) throw std::runtime_error("void cells: more cells than ids");
  requireIdsFit(std::uint64_t(s.nReal) + voids, "void cells");
  s = std::move(out);
  return voids;
}

GridDims voidGridDims(const SiteLattice& l, std::size_t cells, int minNz) {
  GridDims d;
  d.nx = int(l.n[0]);
  d.ny = int(l.n[1]);
  const std::size_t layer = std::size_t(d.nx) * std::size_t(d.ny);
  d.nz = std::max<int>(minNz, int((cells + layer - 1) / layer));
  return d;
}

}  // namespace ngrid
