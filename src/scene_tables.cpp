// The tables of a scene file, one reader each (README "Scene keys").
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "kernels/exact_search.hpp"
#include "scene_reader.hpp"
#include "search_choice.hpp"

namespace ngrid::scene_detail {

namespace {

// A character of `name` that may not stand in a file name, said so that the message can be read
// (the character itself may be a NUL or an escape).
std::string describeNameCharacter(unsigned char c) {
  static const char* const kControlNames[32] = {"NUL", "SOH", "STX", "ETX", "EOT", "ENQ", "ACK", "BEL",
                                                "BS",  "TAB", "LF",  "VT",  "FF",  "CR",  "SO",  "SI",
                                                "DLE", "DC1", "DC2", "DC3", "DC4", "NAK", "SYN", "ETB",
                                                "CAN", "EM",  "SUB", "ESC", "FS",  "GS",  "RS",  "US"};
  char code[16];
  if (c < 32 || c == 127) {
    std::snprintf(code, sizeof code, "U+%04X", unsigned(c));
    return std::string(code) + " (" + (c == 127 ? "DEL" : kControlNames[c]) + ", a control character)";
  }
  if (c >= 128) {
    std::snprintf(code, sizeof code, "0x%02X", unsigned(c));
    return std::string("the byte ") + code + " (not ASCII)";
  }
  if (c == '/' || c == '\\') return std::string("'") + char(c) + "' (a path separator)";
  if (c == ' ') return "' ' (a space)";
  return std::string("'") + char(c) + "'";
}

// `name` as it can be printed: control and non-ASCII bytes as \xHH.
std::string printableName(const std::string& name) {
  std::string out;
  for (unsigned char c : name) {
    if (c >= 32 && c < 127) {
      out += char(c);
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02X", unsigned(c));
      out += hex;
    }
  }
  return out;
}

}  // namespace

void readName(Reader& r, Scene& s) {
  const std::string& origin = r.origin();
  s.name = r.string("name", s.name, {});
  // The name is the base of every snapshot file's name (NAME_STEP.vtp, NAME.pvd, ...) and stands
  // unescaped in the series' XML: a NUL cut the names short, a '/' or ".." left the folder, a leading
  // '.' hid every file. The length is checked against the output folder's file system at the start
  // of a run (src/run_command.cpp), where the folder is known.
  const std::string rule = "a scene's name is the base of its snapshot files' names: ASCII letters, digits, '_', "
                           "'-' and '.', not starting with '.'";
  if (s.name.empty()) fail(origin, "name must not be empty (" + rule + ")");
  for (std::size_t i = 0; i < s.name.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(s.name[i]);
    if (c < 128 && std::isalnum(c)) continue;
    if (c == '_' || c == '-' || (c == '.' && i > 0)) continue;
    if (c == '.')
      fail(origin, "name \"" + printableName(s.name) + "\" starts with '.': its files would be hidden (\".\" and \"..\" "
                   "name folders; " + rule + ")");
    fail(origin, "name \"" + printableName(s.name) + "\" has " + describeNameCharacter(c) + " at position " +
                     std::to_string(i + 1) + " (" + rule + ")");
  }
}

void readBox(Reader& r, Scene& s) {
  const std::string& origin = r.origin();
  s.boxMin = r.vec3("box.min", {}, true);
  s.boxMax = r.vec3("box.max", {}, true);
  for (int a = 0; a < 3; ++a)
    if (!(s.boxMax[a] > s.boxMin[a]))
      fail(origin, "box.max must exceed box.min on every axis, axis " + std::to_string(a) + " has min " +
                       std::to_string(s.boxMin[a]) + " and max " + std::to_string(s.boxMax[a]));
}

bool overlapBlocks(const Vec3d& amin, const Vec3d& amax, const Vec3d& bmin, const Vec3d& bmax);

void readFluid(Reader& r, Scene& s) {
  const std::string& origin = r.origin();
  const toml::node* fluid = r.find("fluid");
  const toml::array* blocks = fluid ? fluid->as_array() : nullptr;
  if (!blocks || blocks->empty()) fail(origin, "at least one [[fluid]] block is required");
  for (std::size_t b = 0; b < blocks->size(); ++b) {
    const std::string p = "fluid[" + std::to_string(b) + "]";
    if (!(*blocks)[b].is_table()) fail(origin, p + " must be a table");
    FluidBlock fb;
    fb.min = r.vec3(p + ".min", {}, true);
    fb.max = r.vec3(p + ".max", {}, true);
    fb.velocity = r.vec3(p + ".velocity", {0, 0, 0});
    for (int a = 0; a < 3; ++a) {
      if (!(fb.max[a] > fb.min[a])) fail(origin, p + ".max must exceed " + p + ".min on axis " + std::to_string(a));
      if (fb.min[a] < s.boxMin[a] || fb.max[a] > s.boxMax[a]) {
        std::ostringstream os;
        os << p << " lies outside the box on axis " << a << ": [" << fb.min[a] << ", " << fb.max[a]
           << "] is not inside [" << s.boxMin[a] << ", " << s.boxMax[a] << "]";
        fail(origin, os.str());
      }
    }
    for (std::size_t o = 0; o < s.fluid.size(); ++o)
      if (overlapBlocks(fb.min, fb.max, s.fluid[o].min, s.fluid[o].max))
        fail(origin, p + " overlaps fluid[" + std::to_string(o) + "]: their particles would coincide");
    s.fluid.push_back(fb);
  }
}

namespace {

const char* const kMuellerKeys[] = {"physics.h", "physics.stiffness", "physics.viscosity", "physics.mass",
                                    "physics.wall_damping", "physics.clamp_negative_pressure"};
const char* const kWcsphKeys[] = {"physics.kernel", "physics.coefh", "physics.coefsound", "physics.viscosity_model",
                                  "physics.alpha", "physics.kinematic_viscosity", "physics.density_diffusion_term",
                                  "physics.density_diffusion", "physics.cfl", "physics.integrator", "physics.verlet_steps",
                                  "physics.density_out_min", "physics.density_out_max", "boundary", "solid"};

// A key of the other model is an error that says so (not an unknown key).
template <std::size_t N>
void rejectOtherModel(const Reader& r, const char* const (&keys)[N], PhysicsModel keysModel, PhysicsModel sceneModel) {
  for (const char* k : keys)
    if (r.present(k))
      fail(r.origin(), std::string(k) + " applies to physics.model = \"" + nameOf(keysModel) +
                           "\" only (this scene runs \"" + nameOf(sceneModel) + "\")");
}

// A key whose absence means a derived value (`derived` says which): a value given must be > 0.
void positiveOrDerived(const Reader& r, const std::string& key, double v, const std::string& derived) {
  if (!r.present(key) || v > 0) return;
  std::ostringstream os;
  os << key << " must be > 0 (leave it out for the default, " << derived << "), got " << v;
  fail(r.origin(), os.str());
}

void readWcsph(Reader& r, Scene& s) {
  const std::string& origin = r.origin();
  rejectOtherModel(r, kMuellerKeys, kModelMueller, s.model);
  s.kernel = r.choice("physics.kernel", s.kernel);
  s.coefh = r.number("physics.coefh", s.coefh);
  if (!(s.coefh >= 0.3 && s.coefh <= 3.0))
    fail(origin, "physics.coefh must be in [0.3, 3] (h = coefh sqrt(3) dp), got " + std::to_string(s.coefh));
  s.coefsound = r.number("physics.coefsound", s.coefsound);
  positive(origin, "physics.coefsound", s.coefsound);
  s.viscosityModel = r.choice("physics.viscosity_model", s.viscosityModel);
  s.alpha = r.number("physics.alpha", s.alpha, 0.0, 1.0, " (Monaghan's artificial viscosity)");
  s.kinematicViscosity = r.number("physics.kinematic_viscosity", s.kinematicViscosity);
  positive(origin, "physics.kinematic_viscosity", s.kinematicViscosity, true);
  s.diffusionTerm = r.choice("physics.density_diffusion_term", s.diffusionTerm);
  s.densityDiffusion = r.number("physics.density_diffusion", s.densityDiffusion);
  if (!(s.densityDiffusion >= 0 && s.densityDiffusion <= 1))
    fail(origin, "physics.density_diffusion must be in [0, 1], got " + std::to_string(s.densityDiffusion));
  s.densityOutMin = r.number("physics.density_out_min", s.densityOutMin);
  s.densityOutMax = r.number("physics.density_out_max", s.densityOutMax);
  if (r.present("physics.density_out_min") != r.present("physics.density_out_max"))
    fail(origin, "physics.density_out_min and physics.density_out_max go together (DualSPHysics' RhopOutMin and "
                 "RhopOutMax, e.g. 700 and 1300): give both or neither");
  if (r.present("physics.density_out_min") &&
      !(s.densityOutMin > 0 && s.densityOutMin < s.restDensity && s.densityOutMax > s.restDensity)) {
    std::ostringstream os;
    os << "physics.density_out_min and _max must hold the rest density inside, 0 < min < " << s.restDensity
       << " < max, got [" << s.densityOutMin << ", " << s.densityOutMax << "]";
    fail(origin, os.str());
  }
  s.cfl = r.number("physics.cfl", s.cfl);
  if (!(s.cfl > 0 && s.cfl <= 1)) fail(origin, "physics.cfl must be in (0, 1], got " + std::to_string(s.cfl));
  s.integrator = r.choice("physics.integrator", s.integrator);
  s.verletSteps = int(r.integer("physics.verlet_steps", s.verletSteps, 1, 100000));  // 1: Euler every step
  if (r.present("physics.verlet_steps") && s.integrator != Integrator::Verlet)
    fail(origin, "physics.verlet_steps applies to physics.integrator = \"verlet\" only (this scene has \"" +
                     std::string(nameOf(s.integrator)) + "\")");
  if (s.diffusionTerm != kDiffusionNone && s.densityDiffusion > 0 && (s.gravity[0] != 0 || s.gravity[1] != 0))
    fail(origin, "physics.density_diffusion_term = \"" + std::string(nameOf(s.diffusionTerm)) +
                     "\" corrects for a hydrostatic column along z: physics.gravity must be [0, 0, g] (set "
                     "physics.density_diffusion_term = \"none\" for another gravity)");
}

void readMueller(Reader& r, Scene& s) {
  const std::string& origin = r.origin();
  rejectOtherModel(r, kWcsphKeys, kModelWcsph, s.model);
  s.h = r.rawNumber("physics.h", 2.0 * s.spacing);
  positive(origin, "physics.h", s.h);
  // Checked before the mass loop of derivePhysics, which runs (2 h / dp + 1)^3 times.
  if (!(s.h > kMinMuellerH * s.spacing && s.h <= kMaxMuellerH * s.spacing)) {
    std::ostringstream os;
    os << "physics.h must be in (" << kMinMuellerH << ", " << kMaxMuellerH << "] spacings (" << kMinMuellerH * s.spacing
       << " m < h <= " << kMaxMuellerH * s.spacing << " m at physics.spacing = " << s.spacing << " m; at 1 a particle has "
       << "no neighbour, beyond 16 no stencil reaches the support), got " << s.h << " m = " << s.h / s.spacing
       << " spacings";
    fail(origin, os.str());
  }
  // 0 stands for "derived" inside the Scene, so a 0 in the scene file is refused rather than
  // silently taken for the default.
  s.stiffness = r.number("physics.stiffness", 0);
  positiveOrDerived(r, "physics.stiffness", s.stiffness, "c0^2");
  s.viscosity = r.number("physics.viscosity", 0);
  positiveOrDerived(r, "physics.viscosity", s.viscosity, "5e-4 rho0 h c0");
  s.mass = r.number("physics.mass", 0);
  positiveOrDerived(r, "physics.mass", s.mass, "the mass that gives the lattice the rest density");
  const double lattice = s.restDensity * s.spacing * s.spacing * s.spacing;  // kg: rho0 dp^3
  if (s.mass > 0 && !(s.mass >= lattice / kMuellerMassFactor && s.mass <= lattice * kMuellerMassFactor)) {
    std::ostringstream os;
    os << "physics.mass must be within a factor " << kMuellerMassFactor << " of rho0 dp^3 = " << lattice
       << " kg, in [" << lattice / kMuellerMassFactor << ", " << lattice * kMuellerMassFactor
       << "] kg (else the lattice starts far from the rest density), got " << s.mass;
    fail(origin, os.str());
  }
  s.wallDamping = r.number("physics.wall_damping", s.wallDamping);
  if (s.wallDamping < 0 || s.wallDamping > 1)
    fail(origin, "physics.wall_damping must be in [0, 1], got " + std::to_string(s.wallDamping));
  s.clampNegativePressure = r.boolean("physics.clamp_negative_pressure", s.clampNegativePressure);
}

}  // namespace

bool overlapBlocks(const Vec3d& amin, const Vec3d& amax, const Vec3d& bmin, const Vec3d& bmax) {
  for (int a = 0; a < 3; ++a)
    if (!(amin[a] < bmax[a] && bmin[a] < amax[a])) return false;
  return true;
}

void readPhysics(Reader& r, Scene& s) {
  const std::string& origin = r.origin();
  s.model = r.choice("physics.model", s.model);
  s.spacing = r.number("physics.spacing", 0);
  positive(origin, "physics.spacing", s.spacing);
  // Positions are floats (7 digits): the box's farthest coordinate must stay within 1e5 spacings of
  // the origin, or neighbouring lattice points would be a few float steps apart.
  double far = 0;
  for (int a = 0; a < 3; ++a) far = std::max({far, std::fabs(s.boxMin[a]), std::fabs(s.boxMax[a])});
  if (far / s.spacing > kMaxSpacingsFromOrigin) {
    std::ostringstream os;
    os << "physics.spacing = " << s.spacing << " m is below the float resolution of the box: its coordinates reach "
       << far << " m, " << far / s.spacing << " spacings from the origin (at most " << kMaxSpacingsFromOrigin
       << "; raise physics.spacing or move the box nearer the origin)";
    fail(origin, os.str());
  }
  s.restDensity = r.number("physics.rest_density", s.restDensity, kMinRestDensity, kMaxRestDensity, " kg/m^3");
  s.gravity = r.vec3("physics.gravity", s.gravity);
  const double g = std::sqrt(s.gravity[0] * s.gravity[0] + s.gravity[1] * s.gravity[1] + s.gravity[2] * s.gravity[2]);
  if (g > kMaxGravity) {
    std::ostringstream os;
    os << "physics.gravity must have a magnitude of at most " << kMaxGravity << " m/s^2 (about 100 g), got " << g;
    fail(origin, os.str());
  }
  s.soundSpeed = r.rawNumber("physics.sound_speed", 0);
  if (!(s.soundSpeed >= 0 && s.soundSpeed <= kMaxSoundSpeed)) {
    std::ostringstream os;
    os << "physics.sound_speed must be 0 (derived) or in (0, " << kMaxSoundSpeed << "] m/s, got " << s.soundSpeed;
    fail(origin, os.str());
  }
  s.dt = r.rawNumber("physics.dt", 0);
  if (!(s.dt == 0 || s.dt >= kMinDt)) {
    std::ostringstream os;
    os << "physics.dt must be 0 (the default step) or at least " << kMinDt << " s, got " << s.dt;
    fail(origin, os.str());
  }
  r.checkFloat("physics.dt", s.dt);
  if (s.model == kModelWcsph) readWcsph(r, s);
  else readMueller(r, s);
}

void readBoundary(Reader& r, Scene& s) {
  if (s.model != kModelWcsph) return;
  const std::string& origin = r.origin();
  s.boundaryFaces = r.strings("boundary.faces", s.boundaryFaces, {"x-", "x+", "y-", "y+", "z-", "z+"});
  for (std::size_t a = 0; a < s.boundaryFaces.size(); ++a)
    for (std::size_t b = a + 1; b < s.boundaryFaces.size(); ++b)
      if (s.boundaryFaces[a] == s.boundaryFaces[b]) fail(origin, "boundary.faces lists \"" + s.boundaryFaces[a] + "\" twice");
  // Left out, the layers are derived from the support (s.boundaryLayers stays 0); 0 given is refused.
  if (const toml::node* n = r.find("boundary.layers"); n && n->is_integer() && n->as_integer()->get() == 0)
    fail(origin, "boundary.layers must be in [1, 16] (leave it out for the default, the layers the kernel support "
                 "reaches: ceil(2h/dp - 1/2)), got 0");
  s.boundaryLayers = int(r.integer("boundary.layers", s.boundaryLayers, 1, 16));
  s.allowThinBoundary = r.boolean("boundary.allow_thin", s.allowThinBoundary);
  s.lattice = r.choice("boundary.lattice", s.lattice);
  s.boundaryModel = r.choice("boundary.model", s.boundaryModel);
  s.mdbcExtrapolation = r.choice("boundary.mdbc_extrapolation", s.mdbcExtrapolation);
  if (r.present("boundary.mdbc_extrapolation") && s.boundaryModel != kBoundaryMdbc)
    fail(origin, "boundary.mdbc_extrapolation applies to boundary.model = \"mdbc\" only (this scene has \"" +
                     std::string(nameOf(s.boundaryModel)) + "\")");
  s.mdbcNoPenetration = r.boolean("boundary.mdbc_no_penetration", s.mdbcNoPenetration);
  if (s.mdbcNoPenetration && s.boundaryModel != kBoundaryMdbc)
    fail(origin, "boundary.mdbc_no_penetration applies to boundary.model = \"mdbc\" only (this scene has \"" +
                     std::string(nameOf(s.boundaryModel)) + "\")");
  if (s.mdbcNoPenetration && s.integrator != Integrator::Symplectic)
    fail(origin, "boundary.mdbc_no_penetration needs physics.integrator = \"symplectic\" (with \"" +
                     std::string(nameOf(s.integrator)) +
                     "\" the reflected velocity breaks the leapfrog's two sequences apart: the small dam break "
                     "diverged at 0.21 s)");
}

void readSolids(Reader& r, Scene& s) {
  if (s.model != kModelWcsph) return;
  const std::string& origin = r.origin();
  const toml::node* node = r.find("solid");
  if (!node) return;
  const toml::array* blocks = node->as_array();
  if (!blocks) fail(origin, "solid must be an array of tables ([[solid]])");
  for (std::size_t b = 0; b < blocks->size(); ++b) {
    const std::string p = "solid[" + std::to_string(b) + "]";
    if (!(*blocks)[b].is_table()) fail(origin, p + " must be a table");
    SolidBlock sb;
    sb.min = r.vec3(p + ".min", {}, true);
    sb.max = r.vec3(p + ".max", {}, true);
    for (int a = 0; a < 3; ++a) {
      if (!(sb.max[a] > sb.min[a])) fail(origin, p + ".max must exceed " + p + ".min on axis " + std::to_string(a));
      // Above an open top a solid may rise out of the tank (DualSPHysics' dam break has a column
      // taller than its walls).
      const bool openAbove = a == 2 && std::find(s.boundaryFaces.begin(), s.boundaryFaces.end(), "z+") == s.boundaryFaces.end();
      if (sb.min[a] < s.boxMin[a] || (sb.max[a] > s.boxMax[a] && !openAbove)) {
        std::ostringstream os;
        os << p << " lies outside the box on axis " << a << ": [" << sb.min[a] << ", " << sb.max[a]
           << "] is not inside [" << s.boxMin[a] << ", " << s.boxMax[a] << "]";
        fail(origin, os.str());
      }
      if (sb.max[a] - sb.min[a] < s.spacing)
        fail(origin, p + " is thinner than one spacing on axis " + std::to_string(a) + ": it would hold no particle");
    }
    s.solids.push_back(sb);
  }
}

void readProbes(Reader& r, Scene& s) {
  const std::string& origin = r.origin();
  s.probeInterval = r.number("run.probe_interval", s.probeInterval);
  positive(origin, "run.probe_interval", s.probeInterval);
  const toml::node* node = r.find("probe");
  if (!node) return;
  const toml::array* list = node->as_array();
  if (!list) fail(origin, "probe must be an array of tables ([[probe]])");
  for (std::size_t i = 0; i < list->size(); ++i) {
    const std::string p = "probe[" + std::to_string(i) + "]";
    if (!(*list)[i].is_table()) fail(origin, p + " must be a table");
    Probe pr;
    pr.name = r.string(p + ".name", "", {});
    if (pr.name.empty()) fail(origin, p + ".name is required");
    for (char c : pr.name)
      if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-'))
        fail(origin, p + ".name must be letters, digits, _ or - (a CSV column), got \"" + pr.name + "\"");
    for (const Probe& o : s.probes)
      if (o.name == pr.name) fail(origin, p + ".name \"" + pr.name + "\" is used by another probe");
    if (!r.present(p + ".kind")) fail(origin, p + ".kind is required (height or pressure)");
    pr.kind = r.choice(p + ".kind", pr.kind);
    pr.position = r.vec3(p + ".position", {}, true);
    for (int a = 0; a < 3; ++a) {
      if (pr.kind == kProbeHeight && a == 2) continue;
      if (pr.position[a] < s.boxMin[a] || pr.position[a] > s.boxMax[a])
        fail(origin, p + ".position lies outside the box on axis " + std::to_string(a));
    }
    s.probes.push_back(pr);
  }
  if (!s.probes.empty() && s.model != kModelWcsph)
    fail(origin, "[[probe]] needs physics.model = \"wcsph\" (the probes interpolate with its kernel)");
}

void readStencil(Reader& r, Scene& s) {
  const std::string& origin = r.origin();
  // WCSPH: the radii follow from the support, 2h / dp cells, with a margin (README "Stencil");
  // keys in the scene override them one by one.
  if (s.model == kModelWcsph) {
    const double support = 2.0 * s.coefh * std::sqrt(3.0);
    const int radius = int(std::ceil(support + kWcsphStencilMargin - 1e-9));
    s.stencil.rx = s.stencil.ry = s.stencil.rz = radius;
    s.stencil.derived = !(r.present("stencil.rx") || r.present("stencil.ry") || r.present("stencil.rz"));
  }
  s.stencil.rx = int(r.integer("stencil.rx", s.stencil.rx, 1, 16));
  s.stencil.ry = int(r.integer("stencil.ry", s.stencil.ry, 1, 16));
  s.stencil.rz = int(r.integer("stencil.rz", s.stencil.rz, 1, 16));
  s.stencil.ellipsoid = r.boolean("stencil.ellipsoid", s.stencil.ellipsoid);
  if (s.model == kModelWcsph) {
    // Every stencil must at least reach the support along each axis.
    const double support = 2.0 * s.coefh * std::sqrt(3.0);
    for (auto [k, v] : {std::pair{"stencil.rx", s.stencil.rx}, {"stencil.ry", s.stencil.ry}, {"stencil.rz", s.stencil.rz}})
      if (v < support) {
        std::ostringstream os;
        os << k << " = " << v << " cells does not reach the kernel support 2h = " << support
           << " spacings: neighbours would be missed on a perfect lattice (use at least " << int(std::ceil(support)) << ")";
        fail(origin, os.str());
      }
  }
}

void readGrid(Reader& r, Scene& s) {
  const std::string& origin = r.origin();
  s.relayoutCheckEvery = int(r.integer("grid.relayout_check_every", s.relayoutCheckEvery, 0, kMaxRunSteps));  // 0: never
  s.relayoutTolerance = r.number("grid.relayout_tolerance", s.relayoutTolerance);
  positive(origin, "grid.relayout_tolerance", s.relayoutTolerance);
  s.recallThreshold = r.number("grid.recall_threshold", s.recallThreshold);
  if (s.recallThreshold < 0 || s.recallThreshold > 1)
    fail(origin, "grid.recall_threshold must be in [0, 1], got " + std::to_string(s.recallThreshold));
  s.voidCellsSet = r.present("grid.void_cells");
  s.voidCells = r.boolean("grid.void_cells", s.voidCells);
  s.brickCells = int(r.integer("grid.brick_cells", s.brickCells, 1, kMaxBrickCells));
  s.binSize = r.number("grid.bin_size", s.binSize);
  if (!(s.binSize >= 0.25 && s.binSize <= 16))
    fail(origin, "grid.bin_size must be in [0.25, 16] supports, got " + std::to_string(s.binSize));
  s.brickExtent = r.vec3("grid.brick_extent", s.brickExtent, false);
  for (int a = 0; a < 3; ++a)
    if (!(s.brickExtent[a] >= 0 && s.brickExtent[a] <= 1000))
      fail(origin, "grid.brick_extent must be in [0, 1000] spacings on every axis, got " +
                       std::to_string(s.brickExtent[a]));
  s.recallSamples = int(r.integer("grid.recall_samples", s.recallSamples, 1, 100000000));
  s.listSkin = r.number("grid.list_skin", s.listSkin);
  if (!(s.listSkin >= 0 && s.listSkin <= 1))
    fail(origin, "grid.list_skin must be in [0, 1] (a fraction of the support; 0: no pair list), got " +
                     std::to_string(s.listSkin));
  s.listCloseFirst = r.boolean("grid.list_close_first", s.listCloseFirst);
  s.listInnerSkin = r.number("grid.list_inner_skin", s.listInnerSkin);
  if (!(s.listInnerSkin >= 0 && s.listInnerSkin <= 1))
    fail(origin, "grid.list_inner_skin must be in [0, 1] (a fraction of the support; 0: no inner list), got " +
                     std::to_string(s.listInnerSkin));
}

void readRun(Reader& r, Scene& s) {
  const std::string& origin = r.origin();
  s.endTime = r.number("run.end_time", s.endTime);
  positive(origin, "run.end_time", s.endTime);
  s.steps = long(r.integer("run.steps", s.steps, 0, kMaxRunSteps));
  s.outputInterval = r.number("run.output_interval", s.outputInterval);
  positive(origin, "run.output_interval", s.outputInterval, true);
  s.checkEvery = int(r.integer("run.check_every", s.checkEvery, 1, kMaxRunSteps));
  s.neighbors = r.choice("run.neighbors", s.neighbors);
  s.finalCheckpoint = r.boolean("run.final_checkpoint", s.finalCheckpoint);
  s.checkpointInterval = r.number("run.checkpoint_interval", s.checkpointInterval);
  positive(origin, "run.checkpoint_interval", s.checkpointInterval, true);
}

void readOutput(Reader& r, Scene& s) { s.format = r.choice("output.format", s.format); }

void readGpu(Reader& r, Scene& s) {
  s.gpuGather = r.choice("gpu.gather", s.gpuGather);
  s.exactKernel = r.choice("gpu.exact_kernel", s.exactKernel);
  s.listWalk = r.choice("gpu.list_walk", s.listWalk);
  s.listBuild = r.choice("gpu.list_build", s.listBuild);
  s.relayoutOnDevice = r.boolean("gpu.relayout_on_device", s.relayoutOnDevice);
  s.listRoom = r.number("gpu.list_room", s.listRoom, 0.0, 4.0, " (the one-pass list build's room, a fraction of a group's last width)");
  s.gpuSortRounds = int(r.integer("gpu.sort_rounds", s.gpuSortRounds, 0, 64));
}

}  // namespace ngrid::scene_detail
