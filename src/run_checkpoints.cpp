#include "run_checkpoints.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "kernels/particle_fields.hpp"
#include "io/checkpoint.hpp"
#include "mpi/collective.hpp"

namespace ngrid {

std::string describeNonFinite(const HostState& s) {
  for (std::size_t c = 0; c < s.size(); ++c) {
    if (!isActive(s.id[c], s.nReal)) continue;  // fillers and void cells carry +inf keys
    const Vec4 p = s.posp[c], v = s.veld[c];
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) && std::isfinite(statePressure(p)) && std::isfinite(v.x) &&
        std::isfinite(v.y) && std::isfinite(v.z) && std::isfinite(stateDensity(v)))
      continue;
    std::ostringstream os;
    os.precision(9);
    os << "particle id " << idOf(s.id[c]) << " has position (" << p.x << ", " << p.y << ", " << p.z << "), velocity (" << v.x
       << ", " << v.y << ", " << v.z << "), density " << stateDensity(v) << ", pressure " << statePressure(p);
    return os.str();
  }
  return "";
}

RunCheckpoints::RunCheckpoints(const Scene& scene, Simulation& sim, RunOutputs& outputs, const std::string& out)
    : scene_(scene), sim_(sim), outputs_(outputs), path_(out + "/checkpoint.h5"), enabled_(NGRID_HAVE_HDF5 != 0),
      cadence_(scene.checkpointInterval) {
  cadence_.resumeAfter(0.0);  // the first checkpoint one interval in, not at t = 0
  if (!enabled_ && sim.comm().root())
    std::fprintf(stderr, "[ngrid] WARNING: checkpoints are DISABLED: this ngrid was built without parallel HDF5 "
                         "(install libhdf5-openmpi-dev and rebuild)\n");
}

void RunCheckpoints::write() {
  if (!enabled_ || last_ == sim_.step()) return;
  outputs_.drain();
  const Comm& comm = sim_.comm();
  io::CheckpointData d;
  d.state = sim_.fetchWithList();  // gathered on rank 0; the other ranks pass an empty block
  collectively(comm, [&] {
    const std::string bad = comm.root() ? describeNonFinite(d.state) : "";
    if (!bad.empty())
      throw std::runtime_error("checkpoint of step " + std::to_string(sim_.step()) + " not written: the state is not "
                               "finite: " + bad);
  });
  if (!comm.root()) {
    d.state = HostState{};
    d.state.dims = sim_.isNgrid() ? sim_.dims() : GridDims{};
    d.state.nReal = sim_.particles();
    d.state.nBound = sim_.particles() - sim_.params().nFluid;
    d.state.withPrev = sim_.wcsph();
  }
  static_cast<RunPoint&>(d) = sim_.point();
  d.scene = scene_.sourceText;
  d.integrator = sim_.integrator();
  io::writeCheckpoint(path_, comm, d);  // agreed over the ranks
  last_ = sim_.step();
}

void RunCheckpoints::restart(const std::string& path, bool quiet) {
  const Comm& comm = sim_.comm();
  io::CheckpointExpect expect;
  expect.particles = sim_.particles();
  expect.boundary = sim_.particles() - sim_.params().nFluid;
  expect.verletMemory = sim_.wcsph() ? 1 : 0;
  expect.integrator = sim_.integrator();
  const io::CheckpointData r = io::readCheckpoint(path, comm, 0, comm.root() ? io::kRestOfGrid : 0, expect);
  if (comm.root() && r.scene != scene_.sourceText) {
    // A restart that only runs longer (--steps, run.end_time) is what restarts are for: no warning.
    std::string keys;
    int n = 0;
    for (const std::string& k : sceneKeysDiffering(r.scene, scene_.sourceText)) {
      if (k == "run.steps" || k == "run.end_time") continue;
      if (n++ < 8) keys += (keys.empty() ? "" : ", ") + k;
    }
    if (n > 8) keys += ", and " + std::to_string(n - 8) + " more";
    if (n > 0)
      std::fprintf(stderr, "[ngrid] warning: %s was written for another scene (it differs in %s); continuing with "
                           "this one\n", path.c_str(), keys.c_str());
  }
  sim_.restore(r, r.state);  // r is where the run stood (a RunPoint) and its state
  outputs_.continueSeries(r.step);
  cadence_.resumeAfter(r.time);
  last_ = sim_.step();
  if (!quiet && comm.root()) std::printf("[ngrid] restarted from %s at step %ld\n", path.c_str(), sim_.step());
}

nlohmann::json RunCheckpoints::summaryJson() const {
  if (!enabled_) return {{"disabled", "built without parallel HDF5"}};
  return {{"path", path_}, {"last_step", last_}, {"interval_s", scene_.checkpointInterval}};
}

}  // namespace ngrid
