#pragma once
// The typed `povray { ... }` block: what the adaptor and the server both need.
// Coordinates stay in waLBerla's frame (x, y, z) and lattice units here; the scene builders swap axes.
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "povstream/config/expression.hpp"
#include "povstream/config/parameter_file.hpp"

namespace povstream::config {

// Inclusive interval of global cells, 1-based: cell i covers [i-1, i] in lattice coordinates.
struct CellBox {
  std::array<int, 3> lo{1, 1, 1};
  std::array<int, 3> hi{0, 0, 0};
  bool empty() const { return hi[0] < lo[0] || hi[1] < lo[1] || hi[2] < lo[2]; }
  std::array<int, 3> size() const {
    return empty() ? std::array<int, 3>{0, 0, 0}
                   : std::array<int, 3>{hi[0] - lo[0] + 1, hi[1] - lo[1] + 1, hi[2] - lo[2] + 1};
  }
  std::int64_t cells() const {
    auto s = size();
    return std::int64_t(s[0]) * s[1] * s[2];
  }
  CellBox intersect(const CellBox& o) const;
  bool contains(const CellBox& o) const;
  CellBox grown(int layers) const;  // `layers` more cells on every side (empty stays empty)
  bool operator==(const CellBox& o) const { return lo == o.lo && hi == o.hi; }
  std::string str() const;  // "<x0,y0,z0> to <x1,y1,z1>"
};

struct DensFieldSpec {
  int id = 0;         // order of definition, from 0
  std::string field;  // e.g. FIELD_VELOCITY
  CellBox box;        // resolved against the domain: a range a..b covers cells max(a,1)..min(b,N)
  // Axes without x/y/z: the box spans the whole domain along them (described by `povstream check`).
  std::array<bool, 3> whole_axis{false, false, false};
  double range_lo = 0.0;  // fmin
  double range_hi = 1.0;  // fmax (> fmin)
  int precision = 1;      // bytes per df3 voxel: 1, 2 or 4
  // POV-Ray's density_file interpolation the scene is built for: 0 none, 1 trilinear, 2 tricubic. It is
  // also the number of cell layers around the box that interpolation reads (halo()): the adaptor ships
  // them (`shipped`), the server writes them into the df3s (clamp-replicated beyond the domain's walls).
  int interpolation = 0;
  CellBox shipped;  // box.grown(halo()) clipped to the domain: the cells the ranks send
  int halo() const { return interpolation; }
  std::optional<int> povvistype;
  // The colour legend drawn beside the picture (docs/SCENE.md, "Legends and the frame stamp"): its look
  // applied to a ramp over `range`. `legend on|off;`, on by default when the look maps values to colours
  // (no PovVisType: the default colour map; or one with a macro).
  bool legend = false;
  std::string label;  // `label TEXT;`: the legend's title; "" -> legend_label() derives it from the field
  std::string unit;   // `unit TEXT;`: shown after the title, e.g. m/s; "" none
  SourceLocation where;
  // The legend's title: `label`, or a name for the solver field (FIELD_VELOCITY: "|u|", FIELD_DENS:
  // "density", FIELD_<NAME>: its lower-case name).
  std::string legend_label() const;
};

// One `flag { value V; povvistype N; wireframe; }` of a CellField. A cell carries the flag when every bit
// of its value is set in its flag field entry ((f & value) == value: waLBerla's flags are bit flags, so a
// value of one bit selects the cells with that bit, whatever else they carry; docs/SCENE.md).
// `value` is an integer, used as it is, or a name, which the adaptor resolves at run time against the names
// the solver gave the flags of that flag field (Adaptor::name_flag), falling back to the built-in table
// (flag_names()) when the solver named none of them: resolve_flag().
struct CellFlagSpec {
  // An integer `value`: it (Listing 10: 256, 512), never 0. A name: its built-in value (flag_names()), 0 if
  // it has none; what the flag selects is only known at run time (resolve_flag).
  std::uint32_t value = 0;
  std::string name;               // `value NAME`: NAME as written; "" for an integer value
  std::optional<int> povvistype;  // PovVisType id; none: the default grey texture
  bool wireframe = false;         // draw the edges of every selected cell
  SourceLocation where;
  // "NOSLIP" for a name, "256" for an integer: how scene comments and messages speak of the flag.
  std::string value_text() const;
};

// A `CellField { x ..; y ..; z ..; flag { ... } ... }` (report section 6).
struct CellFieldSpec {
  int id = 0;                        // order of definition, as DensFields
  std::string field = "FLAG_FIELD";  // the solver's flag field it shows (`field`, optional)
  CellBox box;                       // clamped to the domain as DensFields are
  std::array<bool, 3> whole_axis{false, false, false};
  std::vector<CellFlagSpec> flags;  // in order of definition; flag index = position here
  bool merge = true;                // `merge off;` keeps one box per cell, as the report does
  SourceLocation where;
};

// A `VectorField { field F; x ..; y ..; z ..; stride S; range a..b; glyphs { } streamlines { } }`
// (povstream's, not the report's; docs/SCENE.md, "Vector fields"): a solver vector field of 3 components
// shown as glyphs (a cone per sample along the vector, sized and coloured by its magnitude) and/or
// streamlines integrated on the server from seed points. The ranks ship the box's cells lo, lo + stride,
// lo + 2 stride, ... along each axis (the sample lattice), 3 components each.
struct VectorFieldSpec {
  int id = 0;  // order of definition, as DensFields
  std::string field;
  CellBox box;
  std::array<bool, 3> whole_axis{false, false, false};
  int stride = 1;  // cells between samples, >= 1
  // The speeds |v| the colour map spans (and glyphs are sized by): `range fmin..fmax`.
  double range_lo = 0.0, range_hi = 1.0;
  std::optional<int> povvistype;  // a PovVisType for glyphs and lines; none: the colour map by |v|

  struct Glyphs {
    double scale = 0;   // a glyph's length per unit of |v|, cells; 0: stride / fmax
    double radius = 0;  // the cone's base radius, cells; 0: stride / 4
  };
  std::optional<Glyphs> glyphs;

  enum class Direction { Forward, Backward, Both };
  struct Streamlines {
    std::vector<Vec3> seeds;  // lattice coordinates (cell i covers [i-1, i]), from line/plane/point blocks
    double step = 0.5;        // arc length of one RK4 step, cells
    double length = 0;        // of each direction, cells; 0: the box's diagonal times 2
    double radius = 0.3;      // the tube's radius, cells
    double stop = 0;          // stagnation: a line ends where |v| <= stop; 0: fmax / 1000
    Direction direction = Direction::Both;
  };
  std::optional<Streamlines> streamlines;

  SourceLocation where;
  // Samples along each axis: (box.hi - box.lo) / stride + 1.
  std::array<int, 3> samples() const;
  // The sample lattice as a box of 1-based sample indices, <1,1,1> to samples(): what payloads are placed in.
  CellBox sample_box() const;
  // The 1-based global cell of sample s (1-based) along `axis`.
  int cell_of_sample(int axis, int s) const { return box.lo[axis] + (s - 1) * stride; }
  // The samples whose cells lie in `cells` (a rank's block), as a box of sample indices (may be empty).
  CellBox samples_in(const CellBox& cells) const;
};

// The built-in flag names: what a `value NAME` selects in a flag field whose flags the solver did not name
// (docs/SCENE.md).
struct FlagName {
  const char* name;
  std::uint32_t value;
};
const std::vector<FlagName>& flag_names();
// The built-in value of `name` (compared canonically), 0 if it has none.
std::uint32_t builtin_flag_value(std::string_view name);

// A name the solver gave a flag of one of its flag fields at run time (Adaptor::name_flag). waLBerla's
// FlagField hands out bits in registration order, so "NoSlip" may be 2 in one solver and 256 in another.
struct SolverFlag {
  std::string name;        // as the solver spells it ("NoSlip"); compared canonically
  std::uint64_t bits = 0;  // never 0; usually one bit
};

// The bits flag `f` of a CellField selects, given the names the solver gave the flags of the CellField's
// flag field (`declared`, empty if it named none). An integer value as it is. A name: if `declared` is not
// empty, the bits of the declared name equal to it canonically (the built-in table does not apply to that
// field); else its built-in value. Returns 0 when there is none and sets `error` to why ("the solver named
// no flag 'NOSLP' in FLAG_FIELD (it named Fluid 1, NoSlip 2); did you mean 'NoSlip'?"), without a place.
std::uint64_t resolve_flag(const CellFlagSpec& f, const std::string& flag_field,
                           const std::vector<SolverFlag>& declared, std::string& error);

// The flag field types whose values can carry every bit of a flag `value`: "u8, u16 or u32", "u16 or
// u32" (256 and up) or "u32" (65536 and up). A flag field of a narrower type never has those bits.
const char* flag_types_that_hold(std::uint32_t value);

// The solver's top-level `freesurface { povvistype N; smoothsurface ISO; digits N; }` block (report Listing 12;
// digits is povstream's). With
// `smoothsurface` the free surface is one welded triangle mesh at that fill level; without it, glyph mode:
// the surface's points drawn with their normals as small cones (at fill level 0.5).
struct FreeSurfaceSpec {
  std::optional<int> povvistype;        // PovVisType id of the surface (mesh) or of its glyphs
  std::optional<double> smoothsurface;  // the iso level, 0 < ISO < 1; none: glyph mode
  // povstream's `digits N`: decimals of the mesh2's vertex coordinates (cells) and normals, 1..9; none:
  // povstream::mesh::kDefaultDigits. Fewer digits, a smaller include (POV-Ray's parse hardly changes).
  std::optional<int> digits;
  // `simplify D;` (mesh mode): the mesh simplified within D cells of the marching-cubes surface, both ways
  // (povstream::mesh::simplify); 0: off.
  double simplify = 0;
  bool glyphs() const { return !smoothsurface; }
  double iso() const { return smoothsurface.value_or(0.5); }  // what inside (liquid) means: fill > iso
  SourceLocation where;
};

struct Photons {
  bool collect = false, target = false, reflection = false, refraction = false;
};

struct VisType {
  int id = 0;
  std::string texture, interior, macro;  // identifiers or inline POV-Ray text, verbatim ("" = none)
  bool hollow = false, no_shadow = false;
  std::optional<Photons> photons;
  bool track = false, force = false;
  SourceLocation where;
};

struct PointLight {
  Vec3 position;
  Vec3 color{1, 1, 1};
};

struct AreaLight {
  Vec3 position;
  Vec3 lowerleft;  // first axis of the light's rectangle (POV-Ray area_light axis 1)
  Vec3 topright;   // second axis (axis 2)
  int sample_x = 1, sample_y = 1;
  std::optional<double> fade_distance, fade_power;
  Vec3 color{1, 1, 1};
};

struct Camera {
  int id = 0;  // order of definition: Cam<id>.pov
  Vec3 position, look_at;
  // `lookAt object<id>_position;` (report Sec. 4): the camera looks at object <id> as dat/Objects_<frame>.inc
  // declares it; look_at is then the domain's centre, for frames in which no such object is known yet.
  std::optional<std::uint64_t> follow;
  std::optional<Vec3> sky;
  std::optional<double> angle;
  std::vector<PointLight> point_lights;
  std::vector<AreaLight> area_lights;
  SourceLocation where;
};

struct Resource {
  std::string file;       // as written
  bool standard = false;  // quoted: a POV-Ray standard include ("textures.inc"); bare: a user file
  int index = -1;         // user files: N of res/resource<N>.inc, from 0 in order; standard: -1
  // `append;`: included at the end of Globals.inc, after the scene's objects, for SDL that uses the
  // generated functions (the report appends Listing 9's isosurface of FIELD_DENS1 to Globals.inc).
  bool append = false;
  SourceLocation where;
  // Set by check_resources() (resources.hpp): where the file was found, or why it was not looked up;
  // "" if it was not checked.
  std::string lookup;
};

enum class QueuePolicy { Drop, Block };
enum class Layout { Seamless, Patches };

struct PovrayConfig {
  int spacing = 1;       // write every spacing-th time step
  std::string filename;  // the report's output directory (the server's --out wins)
  std::string server;    // endpoint, "" if not given
  // CURVE (docs/RELIABILITY.md, "Security"): the server's public key (Z85) and the path of this client's
  // key file; POVSTREAM_SERVER_KEY / POVSTREAM_CLIENT_KEY override them. Both empty: plaintext.
  std::string server_key, client_key;
  SourceLocation server_key_where, client_key_where;
  QueuePolicy queue_policy = QueuePolicy::Drop;
  double queue_mb = 256;        // bytes the adaptor may hold in flight per rank
  double block_timeout_s = 10;  // block policy: longest wait before dropping anyway
  double close_timeout_s = 10;  // close: longest wait to flush
  double heartbeat_s = 1;       // the adaptor's heartbeat when it sends nothing else (0: none)
  double server_timeout_s = 5;  // no answer from the server this long after a frame: it is gone
  Layout layout = Layout::Seamless;
  std::array<int, 3> domain{0, 0, 0};  // the domain's cells it was typed against (0: unknown)
  std::vector<DensFieldSpec> densfields;
  std::vector<CellFieldSpec> cellfields;
  std::vector<VectorFieldSpec> vectorfields;
  std::optional<FreeSurfaceSpec> freesurface;  // the top-level freesurface block, if there is one
  std::map<int, VisType> vistypes;
  std::vector<Camera> cameras;
  // The frame's stamp, a line with its time step (and physical time when `dt` is given) in a corner of
  // every picture: `stamp on|off;`, on by default.
  bool stamp = true;
  std::optional<double> dt;  // `dt SECONDS;`: the solver's time step, for the stamp's physical time
  std::vector<Resource> resources;
  std::vector<std::string> warnings;  // "file:line:col: warning: ..." (blocks of later issues, ...)

  // Field names the scene needs (the solver may skip the others), flag fields of CellFields included.
  std::set<std::string> fields() const;
};

// Finds the povray block and types it. Throws ConfigError with the place and cause.
// A file without a povray block is an error.
PovrayConfig load_povray(const ParameterFile& file, const Domain& domain);

// The solver's own idea of the domain: the first top-level block other than povray with a key
// `domain <X,Y,Z>` (and optionally `dx`); Domain::where and Domain::dx_where are those keys' values.
// nullopt if none.
std::optional<Domain> find_domain(const ParameterFile& file);

// Human-readable summary of what was understood (blocks, DensFields with resolved boxes, cameras,
// resources, warnings) and of the top-level blocks other than povray, which it does not check: what
// `povstream check` prints.
std::string describe(const ParameterFile& file, const PovrayConfig& config, const Domain& domain);

}  // namespace povstream::config
