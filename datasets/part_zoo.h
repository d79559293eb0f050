#pragma once
/// @file
/// The part zoo: procedural, watertight meshes of the shapes bin picking meets, for developing
/// and testing work detection on more than the shipped T-LESS parts.
///
/// Each family is a solid described by a signed distance (boxes, cylinders, extruded and
/// revolved outlines, bent sheet, a torus for elbows, combined by min/max and, for castings, a
/// smooth union that leaves fillets), meshed by geometry::MeshFromDistance on a grid fine enough
/// for the family's thinnest feature: every mesh is closed and wound outward, planar faces are
/// planar, and edges are cut off by less than a grid cell (0.2 to 1.5 mm).
///
/// Families and their parameters (millimetres; `binpick parts list` prints them with defaults):
///   plate    flat plate with round holes along it and an optional slot (length, width, thickness, holes, hole_d, slot, corner_r)
///   bracket  bent sheet, variant L, U or Z, a hole in every long enough flange (a, b, c, width, thickness, bend_r, hole_d)
///   shaft    up to three coaxial steps with chamfered ends (d1, l1, d2, l2, d3, l3, chamfer)
///   washer   flat ring (outer_d, inner_d, thickness)
///   tube     straight tube (outer_d, inner_d, length)
///   elbow    bent tube (outer_d, inner_d, bend_r, angle)
///   nut      hexagon nut, chamfered (across_flats, thickness, bore_d)
///   bolt     hexagon-head bolt (across_flats, head, d, length)
///   profile  extruded section, variant T, L, U or H, chamfered outer corners (height, width, web, flange, length, chamfer)
///   gear     spur gear with involute teeth and a bore (teeth, module, thickness, bore_d)
///   block    cast block with round bosses on top, filleted, bored through the bosses (length, width, height, bosses, boss_d, boss_h, bore_d, fillet)
///
/// The zoo (PartZoo) is a fixed list of named parts of these families, split once into a
/// development set (detection may be tuned on it) and a test set (only reported, on new seeds
/// each time). docs/part-zoo.md lists the same parts.

#include <map>
#include <string>
#include <vector>

#include "binpick/geometry/mesh.h"

namespace binpick::datasets {

struct PartSpec {
  std::string family;
  std::string variant;                    ///< bracket: L, U, Z; profile: T, L, U, H; else empty.
  std::map<std::string, double> params;   ///< mm (counts as numbers); missing ones take the family's defaults.
};

/// The family names, in the order above.
std::vector<std::string> PartFamilies();
/// A family's parameters with their defaults (mm), and its variants (empty when it has none;
/// the first is the default). Throws spec::SpecError for an unknown family.
std::map<std::string, double> FamilyDefaults(const std::string& family);
std::vector<std::string> FamilyVariants(const std::string& family);

/// The part's mesh, metres, centred on its bounding box. Throws spec::SpecError naming the bad
/// field: an unknown family, variant or parameter, a non-finite or non-positive size, or sizes
/// that contradict each other (a bore wider than the part, a hole wider than its flange, ...).
geometry::TriangleMesh MakePart(const PartSpec& spec);

/// The grid cell MakePart meshes a part on, metres: a quarter of its thinnest feature, at least
/// 0.2 mm, and coarse enough that a part stays near 150,000 triangles (at most 1.5 mm).
double PartCell(const PartSpec& spec);

struct ZooPart {
  std::string name;         ///< e.g. "bracket_l_60".
  PartSpec spec;
  bool test = false;        ///< In the test set (else the development set).
  std::string kind;         ///< What it stands for: "thin and flat", "rotationally symmetric", ...
};

/// The zoo's procedural parts (the shipped T-LESS parts, data/parts/tless, belong to the
/// development set and are not listed here).
const std::vector<ZooPart>& PartZoo();

}  // namespace binpick::datasets
