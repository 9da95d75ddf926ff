// Helpers shared by the tests: random particle sets and brute-force references.
#pragma once
#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "kernels/host_state.hpp"

namespace ngrid::test {

enum class Cloud { Lattice, Random, Clustered };

// n particles in a cube of side `side` (m): a jittered lattice, uniform random, or Gaussian clusters.
inline HostState makeCloud(Cloud kind, int perSide, float spacing, unsigned seed) {
  std::mt19937 rng(seed);
  HostState s;
  const float side = perSide * spacing;
  std::uniform_real_distribution<float> u(0.0f, side), jit(-0.2f * spacing, 0.2f * spacing);
  const int n = perSide * perSide * perSide;
  std::vector<Vec4> centres;
  std::normal_distribution<float> g(0.0f, 2.0f * spacing);
  for (int c = 0; c < 8; ++c) centres.push_back({u(rng), u(rng), u(rng), 0});
  for (int q = 0; q < n; ++q) {
    Vec4 p{};
    if (kind == Cloud::Lattice) {
      const int i = q % perSide, j = (q / perSide) % perSide, k = q / (perSide * perSide);
      p = {(i + 0.5f) * spacing + jit(rng), (j + 0.5f) * spacing + jit(rng), (k + 0.5f) * spacing + jit(rng), 0};
    } else if (kind == Cloud::Random) {
      p = {u(rng), u(rng), u(rng), 0};
    } else {
      const Vec4& c = centres[q % centres.size()];
      p = {c.x + g(rng), c.y + g(rng), c.z + g(rng), 0};
    }
    s.posp.push_back(p);
    s.veld.push_back({0, 0, 0, 1000});
    s.id.push_back(std::uint32_t(q));
  }
  s.nReal = std::uint32_t(n);
  return s;
}

// Brute-force neighbour ids within h (strict), self excluded, for particle index c.
inline std::vector<std::uint32_t> bruteNeighbours(const HostState& s, std::size_t c, float h) {
  std::vector<std::uint32_t> out;
  const float h2 = h * h;
  for (std::size_t n = 0; n < s.size(); ++n) {
    if (n == c || !isActive(s.id[n], s.nReal)) continue;
    const float dx = s.posp[c].x - s.posp[n].x, dy = s.posp[c].y - s.posp[n].y, dz = s.posp[c].z - s.posp[n].z;
    if (dx * dx + dy * dy + dz * dz < h2) out.push_back(s.id[n]);
  }
  std::sort(out.begin(), out.end());
  return out;
}

inline void shuffle(HostState& s, unsigned seed) {
  std::mt19937 rng(seed);
  for (std::size_t i = s.size(); i > 1; --i) {
    std::size_t j = rng() % i;
    std::swap(s.posp[i - 1], s.posp[j]);
    std::swap(s.veld[i - 1], s.veld[j]);
    std::swap(s.id[i - 1], s.id[j]);
  }
}

inline std::string testDataPath(const std::string& name) { return std::string(NGRID_TEST_DATA) + "/" + name; }

}  // namespace ngrid::test
