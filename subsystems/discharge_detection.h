#pragma once
/// @file
/// The discharge position detection subsystem (spec 3.2.1.17, 3.2.1.18, 3.2.3.8): free places
/// for the held part in the candidate areas (containers, trays), from a depth frame.
///
/// Per candidate area (a world box whose lower face is the container's floor): a height map
/// over its floor (`cell_m` cells, each the highest measured point above it inside the area);
/// a cell is occupied when that height is more than `floor_tolerance_m` above the floor, or
/// when nothing was measured there (a place the camera cannot vouch for is not free). The
/// part's footprint (the request's `part_extent_m` when it has one, else the detector's own:
/// the work-frame bounding box, placed upright as in the work frame) grown by `clearance_m` on
/// every side must cover only free cells, either way round (0 or 90 deg about
/// z). Fill order: areas in the order given; inside an area, row by row from the area's start
/// corner (the first row along x at the lowest y, then the next row), as one fills a tray.
/// Returned candidates do not overlap each other.
///
/// Unmeasured cells are not simply occupied: a connected region of them that is bordered by
/// floor cells, and by higher cells only on the side of the camera or the projector (the
/// occluder whose shadow it is), is free; any other unmeasured region is occupied. Something
/// wholly inside a shadow, lower than the line of sight over it, cannot be seen by any camera;
/// something partly seen that reaches into a shadow borders it on its far side and keeps it
/// occupied.
///
/// Confidence: the free margin around the footprint (the largest extra growth, up to
/// `confident_margin_m`, that stays on free cells) plus the clearance, over confident_margin_m
/// plus the clearance: 1 when there is a full confident margin all round.
///
/// The candidate areas are given in the discharge sensor's frame, as the spec says: the place
/// box expressed in the sensor frame's axes (exact when the sensor looks along world axes, as
/// an overhead tray camera does; otherwise the sensor-frame box that encloses it).

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "binpick/module/spec/crs.h"
#include "binpick/module/spec/interfaces.h"
#include "binpick/sensor/fixed_sensor.h"
#include "binpick/geometry/mesh.h"
#include "binpick/subsystems/work_detector.h"

namespace binpick::subsystems {

struct DischargeOptions {
  double cell_m = 0.0025;             ///< Height map cell, m.
  double floor_tolerance_m = 0.004;   ///< Cells higher than floor + this are occupied, m.
  double clearance_m = 0.0025;        ///< Free space required around the footprint, m.
  double confident_margin_m = 0.02;   ///< Margin that gives confidence 1, m.
  int max_candidates = 5;             ///< At most this many per request.
  /// A structured-light projector (or ToF illuminator) beside the camera, in the sensor frame,
  /// m: the shadows it casts are explained like the camera's own occlusions.
  std::optional<Eigen::Vector3d> projector_S;
  spec::CrsId position_crs = spec::crs::kDefaultPosition;  ///< Layout of the returned areas.

  /// Throws spec::SpecError naming the bad field.
  void Validate() const;
};

/// The part to be placed: its footprint in the work frame.
struct PartFootprint {
  Eigen::Vector2d size_m = Eigen::Vector2d::Zero();  ///< x, y extent of the part, m.
  double height_m = 0;                               ///< z extent, m.
  /// The work frame's origin relative to the footprint's centre on the floor (for the place
  /// pose a caller derives: X_W,place = translation(box centre on the floor) * offset).
  Eigen::Vector3d origin_offset_m = Eigen::Vector3d::Zero();

  /// The bounding box of a mesh in its own (work) frame. Throws spec::SpecError for an empty mesh.
  static PartFootprint OfMesh(const geometry::TriangleMesh& mesh);
};

/// Why an area gave no (or fewer) candidates, per area of the last request.
struct DischargeAreaReport {
  std::size_t area_index = 0;
  double occupied_share = 0;  ///< Of the area's floor cells (measured higher, or unmeasured).
  std::size_t candidates = 0;
  std::string reason;         ///< Empty when it gave a candidate.
  /// The height map's cells (nx x ny, row-major from the area's start corner, cell_m each):
  /// what the detector made of each, for pictures.
  enum Cell : std::uint8_t { kFloor = 0, kHigh = 1, kUnseen = 2, kShadow = 3, kPlaced = 4 };
  int nx = 0, ny = 0;
  std::vector<std::uint8_t> cells;
};

class HeightMapDischargeDetector final : public spec::DischargeDetector {
 public:
  /// Frames come from `source` (not owned; must outlive the detector). Throws spec::SpecError
  /// for bad options or a bad footprint.
  HeightMapDischargeDetector(sensor::DepthSource* source, PartFootprint part, DischargeOptions options = {});

  /// The part the next requests place (the work type of the command at hand).
  void SetPart(PartFootprint part);

  /// Free places inside `request.areas`, in fill order. An invalid area (degenerate, not
  /// finite) throws spec::SpecError naming it; nothing fitting is a result with no candidates
  /// (the reasons are in last_report()).
  [[nodiscard]] spec::DischargeDetectionResult DetectDischargePosition(const spec::DischargeDetectionRequest& request,
                                                                       const spec::StopCondition& stop) override;

  /// The same on a given frame (tests, tools).
  [[nodiscard]] spec::DischargeDetectionResult Detect(const spec::DischargeDetectionRequest& request,
                                                      const sensor::StampedDepthFrame& frame) const;

  /// Per area of the last request: occupancy and why nothing fitted.
  [[nodiscard]] std::vector<DischargeAreaReport> last_report() const { return last_report_; }

 private:
  sensor::DepthSource* source_;
  PartFootprint part_;
  DischargeOptions options_;
  mutable std::vector<DischargeAreaReport> last_report_;
};

/// A returned candidate's place as a world box (for checks and pictures): the candidate's
/// sensor-frame box mapped through X_WS (exact for sensors looking along world axes).
Eigen::AlignedBox3d CandidateBoxInWorld(const spec::DischargeCandidate& candidate, const Eigen::Isometry3d& X_WS);

}  // namespace binpick::subsystems
