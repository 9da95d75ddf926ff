#include "scene.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <toml++/toml.h>

#include "scene_reader.hpp"

namespace ngrid {
namespace {

using namespace scene_detail;

constexpr std::uintmax_t kMaxSceneBytes = std::uintmax_t(16) << 20;  // 16 MiB

// A run to run.end_time of less than one step, or of more than kMaxRunSteps steps, is refused with
// its step (run.steps > 0 bounds itself). WCSPH's variable step is at most its value at rest, dtEstimate.
void checkStepCount(const Scene& s, const DerivedPhysics& d);

void applyOverride(toml::table& root, const std::string& origin, const std::string& kv) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos || eq == 0)
    throw std::runtime_error("--set expects key=value, got \"" + kv + "\"");
  const std::string key = kv.substr(0, eq);
  std::string value = kv.substr(eq + 1);
  toml::table patch;
  try {
    patch = toml::parse(key + " = " + value);
  } catch (const toml::parse_error&) {
    // A bare word is taken as a string: --set run.neighbors=uniform.
    try {
      patch = toml::parse(key + " = \"" + value + "\"");
    } catch (const toml::parse_error& e) {
      throw std::runtime_error("--set " + kv + ": cannot parse: " + std::string(e.description()));
    }
  }
  (void)origin;
  // Merge the patch into root, creating tables on the way.
  std::function<void(toml::table&, const toml::table&)> merge = [&](toml::table& dst, const toml::table& src) {
    for (auto&& [k, v] : src) {
      if (auto st = v.as_table()) {
        toml::node* existing = dst.get(k);
        if (!existing || !existing->is_table()) dst.insert_or_assign(k, toml::table{});
        merge(*dst.get(k)->as_table(), *st);
      } else {
        dst.insert_or_assign(k, v);
      }
    }
  };
  merge(root, patch);
}

}  // namespace

void snapToBoxLattice(Scene& s) {
  const double dp = s.spacing;
  // The nearest cell face to x on axis a (the cells of a spacing from the box's lower corner).
  auto snap = [&](double x, int a) { return s.boxMin[a] + std::floor((x - s.boxMin[a]) / dp + 0.5) * dp; };
  for (int a = 0; a < 3; ++a) {
    s.boxMax[a] = snap(s.boxMax[a], a);
    for (FluidBlock& b : s.fluid) b.min[a] = snap(b.min[a], a), b.max[a] = snap(b.max[a], a);
    for (SolidBlock& b : s.solids) b.min[a] = snap(b.min[a], a), b.max[a] = snap(b.max[a], a);
  }
}

Scene parseScene(const std::string& text, const std::string& origin, const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse(text, origin);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << "line " << e.source().begin.line << ", column " << e.source().begin.column << ": " << e.description();
    fail(origin, os.str());
  }
  for (const auto& kv : overrides) applyOverride(root, origin, kv);

  Reader r(root, origin);
  Scene s;
  readName(r, s);
  readBox(r, s);
  readFluid(r, s);
  readPhysics(r, s);
  readBoundary(r, s);
  readSolids(r, s);
  if (s.lattice == Lattice::Box) snapToBoxLattice(s);
  readProbes(r, s);
  readStencil(r, s);
  readGrid(r, s);
  readRun(r, s);
  readOutput(r, s);
  readGpu(r, s);
  r.rejectUnknown(root, "");

  std::ostringstream os;
  os << root;
  s.sourceText = os.str();
  const DerivedPhysics d = derivePhysics(s);  // validates dt, c0 and the viscosity against their bounds
  checkStepCount(s, d);
  return s;
}

namespace {

// Every leaf of a TOML tree as "dotted.key" (arrays of tables indexed: fluid[1].min) -> its text.
void flattenToml(const toml::node& n, const std::string& key, std::map<std::string, std::string>& out) {
  if (const toml::table* t = n.as_table()) {
    for (const auto& [k, v] : *t) flattenToml(v, key.empty() ? std::string(k.str()) : key + "." + std::string(k.str()), out);
    return;
  }
  if (const toml::array* a = n.as_array(); a && a->is_array_of_tables()) {
    for (std::size_t i = 0; i < a->size(); ++i) flattenToml(*a->get(i), key + "[" + std::to_string(i) + "]", out);
    return;
  }
  std::ostringstream os;
  if (const toml::array* a = n.as_array()) os << *a;
  else n.visit([&](const auto& v) { os << v; });
  out[key] = os.str();
}

}  // namespace

std::vector<std::string> sceneKeysDiffering(const std::string& a, const std::string& b) {
  std::map<std::string, std::string> fa, fb;
  try {
    flattenToml(toml::parse(a), "", fa);
    flattenToml(toml::parse(b), "", fb);
  } catch (const std::exception&) {
    return {"(a scene text that does not parse)"};
  }
  std::vector<std::string> out;
  for (const auto& [k, v] : fa) {
    const auto it = fb.find(k);
    if (it == fb.end() || it->second != v) out.push_back(k);
  }
  for (const auto& [k, v] : fb)
    if (!fa.count(k)) out.push_back(k);
  return out;
}

Scene loadSceneFile(const std::string& path, const std::vector<std::string>& overrides) {
  // Only a regular file: a FIFO would block the open, a device such as /dev/zero never ends.
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(st)) throw std::runtime_error("scene " + path + ": cannot open file");
  if (!std::filesystem::is_regular_file(st)) {
    const char* what = std::filesystem::is_directory(st)  ? "a directory"
                       : std::filesystem::is_fifo(st)     ? "a FIFO"
                       : std::filesystem::is_socket(st)   ? "a socket"
                       : std::filesystem::is_character_file(st) || std::filesystem::is_block_file(st) ? "a device"
                                                          : "a special file";
    throw std::runtime_error("scene " + path + ": is " + std::string(what) + ", not a regular file (a scene is a TOML file)");
  }
  const auto size = std::filesystem::file_size(path, ec);
  auto tooLarge = [&](const std::string& size) {
    return std::runtime_error("scene " + path + ": " + size + ", over the " + std::to_string(kMaxSceneBytes >> 20) +
                              " MiB a scene file may have (a scene is a short TOML text)");
  };
  if (!ec && size > kMaxSceneBytes) throw tooLarge(std::to_string(size) + " bytes");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("scene " + path + ": cannot open file");
  // Read at most one byte past the cap, whatever the size said (the file may grow meanwhile).
  std::string text(kMaxSceneBytes + 1, '\0');
  in.read(text.data(), std::streamsize(text.size()));
  text.resize(std::size_t(in.gcount()));
  if (in.bad()) throw std::runtime_error("scene " + path + ": read error");
  if (text.size() > kMaxSceneBytes) throw tooLarge("more than " + std::to_string(kMaxSceneBytes) + " bytes read");
  return parseScene(text, path, overrides);
}

Scene defaultScene(const std::vector<std::string>& overrides) {
  return parseScene(defaultSceneText(), "<default dam break>", overrides);
}

namespace {

double gravityMagnitude(const Scene& s) {
  return std::sqrt(s.gravity[0] * s.gravity[0] + s.gravity[1] * s.gravity[1] + s.gravity[2] * s.gravity[2]);
}

// c0, set or derived (`source` says how), must be at most kMaxSoundSpeed and faster than the flow:
// the blocks' initial speeds and the free fall over the fluid's height, sqrt(2 g H).
void checkSoundSpeed(const Scene& s, const DerivedPhysics& d, const std::string& source) {
  double flow = std::sqrt(2.0 * gravityMagnitude(s) * d.fluidHeight);
  for (const FluidBlock& b : s.fluid)
    flow = std::max(flow, std::sqrt(b.velocity[0] * b.velocity[0] + b.velocity[1] * b.velocity[1] +
                                    b.velocity[2] * b.velocity[2]));
  std::ostringstream os;
  if (d.c0 > kMaxSoundSpeed)
    os << "scene: the sound speed c0 = " << d.c0 << " m/s (" << source << ") exceeds " << kMaxSoundSpeed
       << " m/s: the time step would be needlessly small";
  else if (!(d.c0 > flow))
    os << "scene: the sound speed c0 = " << d.c0 << " m/s (" << source << ") is not above the flow's speed " << flow
       << " m/s (the blocks' velocities and the free fall sqrt(2 g H) over H = " << d.fluidHeight
       << " m): weakly compressible SPH needs c0 well above it (10 times is usual)";
  else
    return;
  throw std::runtime_error(os.str());
}

// Explicit viscous diffusion is stable for dt <= 0.125 kh^2 / nu (Morris et al. 1997).
void checkViscousStep(double dt, double kh, double nu, const std::string& what) {
  if (!(nu > 0)) return;
  const double bound = 0.125 * kh * kh / nu;
  if (dt <= bound) return;
  std::ostringstream os;
  os << "scene: " << what << " gives nu = " << nu << " m^2/s, whose explicit diffusion limit 0.125 kh^2 / nu = "
     << bound << " s (kh = " << kh << " m) is below the time step " << dt
     << " s: the viscous term would be unstable (lower the viscosity or set a smaller physics.dt)";
  throw std::runtime_error(os.str());
}

void deriveMueller(const Scene& s, DerivedPhysics& d) {
  d.wcsph = false;
  d.h = s.h;
  // The sound speed: given, or that of a given stiffness (k = c0^2), or 10 sqrt(2 g H).
  d.c0 = s.soundSpeed > 0   ? s.soundSpeed
         : s.stiffness > 0 ? std::sqrt(s.stiffness)
                           : 10.0 * std::sqrt(2.0 * gravityMagnitude(s) * d.fluidHeight);
  if (!(d.c0 > 0))
    throw std::runtime_error("scene: the sound speed derives from gravity and fluid height and is 0; "
                             "set physics.sound_speed");
  checkSoundSpeed(s, d, s.soundSpeed > 0 ? "physics.sound_speed"
                        : s.stiffness > 0 ? "sqrt(physics.stiffness)"
                                          : "10 sqrt(2 g H)");
  d.stiffness = s.stiffness > 0 ? s.stiffness : d.c0 * d.c0;
  d.viscosity = s.viscosity > 0 ? s.viscosity : 5e-4 * s.restDensity * d.h * d.c0;
  if (s.mass > 0) {
    d.mass = s.mass;
  } else {
    // The mass that gives an interior lattice particle exactly the rest density.
    const double h2 = d.h * d.h;
    const int n = static_cast<int>(std::ceil(d.h / s.spacing));
    double sum = 0;
    for (int i = -n; i <= n; ++i)
      for (int j = -n; j <= n; ++j)
        for (int k = -n; k <= n; ++k) {
          const double r2 = s.spacing * s.spacing * (i * i + j * j + k * k);
          if (r2 < h2) sum += std::pow(h2 - r2, 3);
        }
    const double poly6 = 315.0 / (64.0 * M_PI * std::pow(d.h, 9));
    d.mass = s.restDensity / (poly6 * sum);
  }
  d.dtMax = 0.25 * d.h / d.c0;
  d.dt = s.dt > 0 ? s.dt : 0.2 * d.h / d.c0;
  d.dtEstimate = d.dt;
  if (d.dt > d.dtMax) {
    std::ostringstream os;
    os << "scene: physics.dt = " << d.dt << " s exceeds the stability bound 0.25 h / c0 = " << d.dtMax
       << " s (h = " << d.h << " m, c0 = " << d.c0 << " m/s)";
    throw std::runtime_error(os.str());
  }
  // Mueller's h is the support radius, twice a smoothing length.
  std::ostringstream visc;
  visc << "physics.viscosity = " << d.viscosity << " Pa s" << (s.viscosity > 0 ? "" : " (derived)");
  checkViscousStep(d.dt, 0.5 * d.h, d.viscosity / s.restDensity, visc.str());
}

void deriveWcsph(const Scene& s, DerivedPhysics& d) {
  d.wcsph = true;
  d.kh = s.coefh * std::sqrt(3.0) * s.spacing;
  d.h = 2.0 * d.kh;
  const double g = gravityMagnitude(s);
  d.c0 = s.soundSpeed > 0 ? s.soundSpeed : s.coefsound * std::sqrt(g * d.fluidHeight);
  if (!(d.c0 > 0))
    throw std::runtime_error("scene: the sound speed coefsound sqrt(g H) is 0 (no gravity or no fluid height); "
                             "set physics.sound_speed");
  checkSoundSpeed(s, d, s.soundSpeed > 0 ? "physics.sound_speed" : "physics.coefsound sqrt(g H)");
  d.mass = s.restDensity * s.spacing * s.spacing * s.spacing;
  d.dtEstimate = s.cfl * d.kh / d.c0;
  d.dtMin = 0.05 * d.kh / d.c0;
  d.dtMax = d.kh / d.c0;
  d.dt = s.dt;
  if (d.dt > d.dtMax) {
    std::ostringstream os;
    os << "scene: physics.dt = " << d.dt << " s exceeds h / c0 = " << d.dtMax << " s (h = " << d.kh
       << " m, c0 = " << d.c0 << " m/s): sound crosses more than a smoothing length in a step (leave physics.dt "
       << "out for the variable step of the CFL condition)";
    throw std::runtime_error(os.str());
  }
  if (s.viscosityModel == kViscosityLaminar) {
    std::ostringstream visc;
    visc << "physics.kinematic_viscosity = " << s.kinematicViscosity << " m^2/s";
    checkViscousStep(d.dt > 0 ? d.dt : d.dtEstimate, d.kh, s.kinematicViscosity, visc.str());
  }
  // Fluid starts half a spacing off a wall's face and its layers sit at (l + 1/2) dp behind it: the
  // support of a fluid particle on the fluid side reaches ceil(2h/dp - 1/2) layers.
  const int support = int(std::ceil(d.h / s.spacing - 0.5 - 1e-9));
  d.boundaryLayers = s.boundaryLayers > 0 ? s.boundaryLayers : support;
  if (d.boundaryLayers < support && !s.allowThinBoundary) {
    std::ostringstream os;
    os << "scene: boundary.layers = " << d.boundaryLayers << " is thinner than the kernel support 2h = "
       << d.h / s.spacing << " dp: a fluid particle at a wall would see through it (" << support
       << " layers needed; boundary.allow_thin = true runs it anyway, as DualSPHysics' single-layer tanks)";
    throw std::runtime_error(os.str());
  }
}

void checkStepCount(const Scene& s, const DerivedPhysics& d) {
  const double dt = d.dt > 0 ? d.dt : d.dtEstimate;
  if (!(dt >= kMinDt)) {
    std::ostringstream os;
    os << "scene: the time step " << dt << " s (h = " << d.h << " m, c0 = " << d.c0 << " m/s) is below " << kMinDt
       << " s: raise physics.spacing or lower physics.sound_speed";
    throw std::runtime_error(os.str());
  }
  if (s.steps > 0) return;
  // A run ends at the first step that reaches end_time: one shorter than a step would be "completed"
  // after 0 steps (under a billionth of one) or stop at a time it was not asked for.
  if (s.endTime < dt) {
    std::ostringstream os;
    os << "scene: run.end_time = " << s.endTime << " s is shorter than one time step, " << dt << " s"
       << (d.dt > 0 ? "" : " (the variable step at rest)") << ": the run would end after 0 steps or overshoot end_time "
       << "in its first (raise run.end_time to at least one step, or set run.steps / --steps)";
    throw std::runtime_error(os.str());
  }
  const double steps = s.endTime / dt;
  if (steps > double(kMaxRunSteps)) {
    std::ostringstream os;
    os << "scene: run.end_time = " << s.endTime << " s at dt = " << dt << " s" << (d.dt > 0 ? "" : " (the variable step at rest)")
       << " needs about " << steps << " steps, more than " << kMaxRunSteps
       << " (shorten run.end_time, raise physics.spacing or physics.dt, or set run.steps)";
    throw std::runtime_error(os.str());
  }
}

}  // namespace

DerivedPhysics derivePhysics(const Scene& s) {
  DerivedPhysics d{};
  double top = s.boxMin[2];
  for (const auto& b : s.fluid) top = std::max(top, b.max[2]);
  d.fluidHeight = top - s.boxMin[2];
  if (s.model == kModelWcsph) deriveWcsph(s, d);
  else deriveMueller(s, d);
  return d;
}

}  // namespace ngrid
