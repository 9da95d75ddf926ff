// The particle state as the grid stores it: one particle per cell, in grid order.
// posp = (x, y, z, pressure), veld = (vx, vy, vz, density) (the slots named in particle_fields.hpp),
// id (the particle code: kind and id, particle_code.hpp). 36 bytes per particle and buffer.
#pragma once
#include <cstddef>
#include <cstdint>

#include "hd.hpp"

namespace ngrid {

struct alignas(16) Vec4 {
  float x, y, z, w;
};

// Cell dimensions of a grid (or of a rank's slab with its halo layers).
struct GridDims {
  int nx = 0, ny = 0, nz = 0;
  NGRID_HD std::size_t cells() const {
    return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) * static_cast<std::size_t>(nz);
  }
  NGRID_HD std::size_t index(int i, int j, int k) const {
    return static_cast<std::size_t>(i) +
           static_cast<std::size_t>(nx) * (static_cast<std::size_t>(j) + static_cast<std::size_t>(ny) * k);
  }
  bool operator==(const GridDims& o) const { return nx == o.nx && ny == o.ny && nz == o.nz; }
  bool operator!=(const GridDims& o) const { return !(*this == o); }
};

// Non-owning view of one buffer of the state (host or device pointers). `prev`, when not null, is
// the model's per-cell memory of the step before (WCSPH's Verlet), moved with its cell by the sorts.
struct StateView {
  Vec4* posp = nullptr;
  Vec4* veld = nullptr;
  std::uint32_t* id = nullptr;
  Vec4* prev = nullptr;
};

struct ConstStateView {
  const Vec4* posp = nullptr;
  const Vec4* veld = nullptr;
  const std::uint32_t* id = nullptr;
  const Vec4* prev = nullptr;
};

constexpr std::size_t kBytesPerParticleBuffer = sizeof(Vec4) * 2 + sizeof(std::uint32_t);

}  // namespace ngrid
