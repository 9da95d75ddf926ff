#include <cstdint>
#include <cstring>
#include <sstream>

#include "atomic_file.hpp"
#include "snapshot_writer.hpp"

namespace ngrid::io {
namespace {

class VtkWriter final : public SnapshotWriter {
 public:
  VtkWriter(std::string dir, std::string base) : dir_(std::move(dir)), base_(std::move(base)) {}

  void write(const HostState& s, const SnapshotInfo& info) override {
    std::vector<float> pts, vel, rho, pr;
    std::vector<std::uint32_t> ids;
    for (std::size_t c = 0; c < s.size(); ++c) {
      if (s.id[c] >= s.nReal) continue;
      pts.insert(pts.end(), {s.posp[c].x, s.posp[c].y, s.posp[c].z});
      vel.insert(vel.end(), {s.veld[c].x, s.veld[c].y, s.veld[c].z});
      rho.push_back(s.veld[c].w);
      pr.push_back(s.posp[c].w);
      ids.push_back(s.id[c]);
    }
    const std::uint64_t n = ids.size();
    std::vector<std::uint32_t> conn(n), offs(n);
    for (std::uint64_t i = 0; i < n; ++i) {
      conn[i] = std::uint32_t(i);
      offs[i] = std::uint32_t(i + 1);
    }
    struct Block {
      const void* data;
      std::uint64_t bytes;
    };
    std::vector<Block> blocks;
    std::uint64_t offset = 0;
    std::ostringstream xml;
    auto array = [&](const char* type, const char* name, int comps, const void* data, std::uint64_t bytes) {
      xml << "        <DataArray type=\"" << type << "\" Name=\"" << name << "\" NumberOfComponents=\"" << comps
          << "\" format=\"appended\" offset=\"" << offset << "\"/>\n";
      blocks.push_back({data, bytes});
      offset += 8 + bytes;
    };
    xml << "<?xml version=\"1.0\"?>\n"
        << "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
        << "  <PolyData>\n"
        << "    <FieldData>\n"
        << "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">"
        << info.time << "</DataArray>\n"
        << "      <DataArray type=\"Int64\" Name=\"Step\" NumberOfTuples=\"1\" format=\"ascii\">" << info.step
        << "</DataArray>\n"
        << "    </FieldData>\n"
        << "    <Piece NumberOfPoints=\"" << n << "\" NumberOfVerts=\"" << n << "\">\n"
        << "      <PointData Scalars=\"density\" Vectors=\"velocity\">\n";
    array("Float32", "velocity", 3, vel.data(), vel.size() * 4);
    array("Float32", "density", 1, rho.data(), rho.size() * 4);
    array("Float32", "pressure", 1, pr.data(), pr.size() * 4);
    array("UInt32", "id", 1, ids.data(), ids.size() * 4);
    xml << "      </PointData>\n      <Points>\n";
    array("Float32", "position", 3, pts.data(), pts.size() * 4);
    xml << "      </Points>\n      <Verts>\n";
    array("UInt32", "connectivity", 1, conn.data(), conn.size() * 4);
    array("UInt32", "offsets", 1, offs.data(), offs.size() * 4);
    xml << "      </Verts>\n    </Piece>\n  </PolyData>\n  <AppendedData encoding=\"raw\">\n   _";

    char name[64];
    std::snprintf(name, sizeof name, "%s_%08ld.vtp", base_.c_str(), info.step);
    {
      AtomicFile f(dir_ + "/" + name);
      f.write(xml.str());
      for (const Block& b : blocks) {
        f.write(&b.bytes, 8);
        f.write(b.data, b.bytes);
      }
      f.write(std::string("\n  </AppendedData>\n</VTKFile>\n"));
      f.commit();
    }
    entries_.push_back({info.time, name});
    writePvd();
  }

  std::vector<std::string> files() const override {
    std::vector<std::string> out;
    for (const auto& e : entries_) out.push_back(e.second);
    out.push_back(base_ + ".pvd");
    return out;
  }

 private:
  void writePvd() {
    std::ostringstream os;
    os.precision(17);
    os << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
       << "  <Collection>\n";
    for (const auto& e : entries_)
      os << "    <DataSet timestep=\"" << e.first << "\" part=\"0\" file=\"" << e.second << "\"/>\n";
    os << "  </Collection>\n</VTKFile>\n";
    AtomicFile f(dir_ + "/" + base_ + ".pvd");
    f.write(os.str());
    f.commit();
  }

  std::string dir_, base_;
  std::vector<std::pair<double, std::string>> entries_;
};

}  // namespace

std::unique_ptr<SnapshotWriter> makeVtkWriter(const std::string& dir, const std::string& baseName) {
  ensureWritableDir(dir);
  return std::make_unique<VtkWriter>(dir, baseName);
}

}  // namespace ngrid::io
