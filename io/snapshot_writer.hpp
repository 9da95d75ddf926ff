// Snapshot writers behind one interface: VTK XML (ParaView), later parallel HDF5 + XDMF.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "src/host_state.hpp"

namespace ngrid::io {

struct SnapshotInfo {
  long step = 0;
  double time = 0;     // s
  std::string scene;   // scene TOML text, stored as metadata where the format allows
};

class SnapshotWriter {
 public:
  virtual ~SnapshotWriter() = default;
  // Writes the real particles of `s` (fillers skipped). Each snapshot is complete or absent.
  virtual void write(const HostState& s, const SnapshotInfo& info) = 0;
  virtual std::vector<std::string> files() const = 0;  // written so far, for the summary
};

// VTK XML PolyData (.vtp, appended raw binary) per snapshot and a .pvd time series.
std::unique_ptr<SnapshotWriter> makeVtkWriter(const std::string& dir, const std::string& baseName);

}  // namespace ngrid::io
