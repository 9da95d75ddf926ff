#include "recall.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace ngrid {
namespace {

struct CellHash {
  float h;
  float lo[3];
  std::vector<std::pair<std::uint64_t, std::uint32_t>> sorted;  // (cell key, state index)

  static std::uint64_t key(std::int64_t x, std::int64_t y, std::int64_t z) {
    return (std::uint64_t(x & 0x1FFFFF) << 42) | (std::uint64_t(y & 0x1FFFFF) << 21) | std::uint64_t(z & 0x1FFFFF);
  }
  std::int64_t cell(float x, int a) const { return std::int64_t(std::floor((x - lo[a]) / h)); }

  CellHash(const HostState& s, float hh) : h(hh) {
    lo[0] = lo[1] = lo[2] = INFINITY;
    for (std::size_t c = 0; c < s.size(); ++c)
      if (isActive(s.id[c], s.nReal)) {
        lo[0] = std::min(lo[0], s.posp[c].x);
        lo[1] = std::min(lo[1], s.posp[c].y);
        lo[2] = std::min(lo[2], s.posp[c].z);
      }
    for (std::size_t c = 0; c < s.size(); ++c)
      if (isActive(s.id[c], s.nReal))
        sorted.push_back({key(cell(s.posp[c].x, 0), cell(s.posp[c].y, 1), cell(s.posp[c].z, 2)), std::uint32_t(c)});
    std::sort(sorted.begin(), sorted.end());
  }

  template <class F>
  void forNear(const Vec4& p, F&& f) const {
    const std::int64_t cx = cell(p.x, 0), cy = cell(p.y, 1), cz = cell(p.z, 2);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const std::uint64_t k = key(cx + dx, cy + dy, cz + dz);
          auto it = std::lower_bound(sorted.begin(), sorted.end(), std::make_pair(k, std::uint32_t(0)));
          for (; it != sorted.end() && it->first == k; ++it) f(it->second);
        }
  }
};

bool within(const Vec4& a, const Vec4& b, float h2) {
  const float dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
  return dx * dx + dy * dy + dz * dz < h2;
}

}  // namespace

RecallStats measureRecall(const HostState& s, const std::vector<CellOffset>& stencil, float h, int samples) {
  RecallStats st;
  const GridDims g = s.dims;
  const std::uint32_t stride = samples <= 0 ? 1u : std::max<std::uint32_t>(1u, s.nReal / std::uint32_t(samples));
  CellHash hash(s, h);
  const float h2 = h * h;
  // The pairs that interact: two fixed boundary particles exchange nothing (WCSPH), so such a pair
  // is neither counted nor missed.
  auto fluid = [&](std::uint32_t code) { return isActiveKind(code, s.nReal, ParticleKind::Fluid); };
  auto interacts = [&](std::uint32_t a, std::uint32_t b) { return fluid(a) || fluid(b); };
  for (std::size_t c = 0; c < s.size(); ++c) {
    const std::uint32_t id = s.id[c];
    if (!isActive(id, s.nReal) || idOf(id) % stride != 0) continue;
    const Vec4 p = s.posp[c];
    long long truth = 0;
    hash.forNear(p, [&](std::uint32_t n) {
      if (n != c && interacts(id, s.id[n]) && within(p, s.posp[n], h2)) ++truth;
    });
    const int i = int(c % g.nx), j = int((c / g.nx) % g.ny), k = int(c / (std::size_t(g.nx) * g.ny));
    long long found = 0;
    for (const CellOffset& o : stencil) {
      const int ii = i + o.di, jj = j + o.dj, kk = k + o.dk;
      if (ii < 0 || jj < 0 || kk < 0 || ii >= g.nx || jj >= g.ny || kk >= g.nz) continue;
      const std::size_t n = g.index(ii, jj, kk);
      if (n != c && isActive(s.id[n], s.nReal) && interacts(id, s.id[n]) && within(p, s.posp[n], h2)) ++found;
    }
    st.truth += truth;
    st.found += found;
    ++st.samples;
  }
  st.recall = st.truth > 0 ? double(st.found) / double(st.truth) : 1.0;
  return st;
}

std::vector<std::vector<std::uint32_t>> exactNeighbourIds(const HostState& s, float h,
                                                          const std::vector<std::uint32_t>& sampleIds) {
  CellHash hash(s, h);
  std::unordered_map<std::uint32_t, std::size_t> where;
  for (std::size_t c = 0; c < s.size(); ++c) where[s.id[c]] = c;
  std::vector<std::vector<std::uint32_t>> out;
  const float h2 = h * h;
  for (std::uint32_t id : sampleIds) {
    const std::size_t c = where.at(id);
    std::vector<std::uint32_t> ns;
    hash.forNear(s.posp[c], [&](std::uint32_t n) {
      if (n != c && within(s.posp[c], s.posp[n], h2)) ns.push_back(s.id[n]);
    });
    std::sort(ns.begin(), ns.end());
    out.push_back(std::move(ns));
  }
  return out;
}

}  // namespace ngrid
