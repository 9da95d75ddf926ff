// Built instead of the HDF5 writers when parallel HDF5 was not found.
#include <stdexcept>

#include "checkpoint.hpp"
#include "snapshot_writer.hpp"

namespace ngrid::io {
namespace {
[[noreturn]] void noHdf5(const std::string& what) {
  throw std::runtime_error(what + ": this ngrid was built without parallel HDF5 (install it, e.g. Debian's "
                           "libhdf5-openmpi-dev, and reconfigure)");
}
}  // namespace

std::unique_ptr<SnapshotWriter> makeHdf5Writer(const std::string&, const std::string&, const Comm&) {
  noHdf5("HDF5 snapshots");
}
void writeCheckpoint(const std::string& path, const Comm&, const CheckpointData&) { noHdf5("checkpoint " + path); }
CheckpointData readCheckpoint(const std::string& path, const Comm&, std::uint64_t, std::uint64_t,
                              const CheckpointExpect&) {
  noHdf5("checkpoint " + path);
}
CheckpointData readCheckpointInfo(const std::string& path, const Comm&, const CheckpointExpect&) {
  noHdf5("checkpoint " + path);
}

}  // namespace ngrid::io
