#include "binpick/subsystems/discharge_detection.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "binpick/module/spec/error.h"
#include "binpick/module/spec/validation.h"

namespace binpick::subsystems {

namespace {

// Counts of occupied cells over rectangles, in O(1) per rectangle.
class Integral {
 public:
  Integral(const std::vector<std::uint8_t>& occupied, int nx, int ny)
      : nx_(nx), sum_(static_cast<std::size_t>(nx + 1) * static_cast<std::size_t>(ny + 1), 0) {
    for (int j = 0; j < ny; ++j) {
      int row = 0;
      for (int i = 0; i < nx; ++i) {
        row += occupied[static_cast<std::size_t>(j) * nx + i];
        at(i + 1, j + 1) = at(i + 1, j) + row;
      }
    }
  }
  // Occupied cells in [i0, i1) x [j0, j1).
  [[nodiscard]] int Count(int i0, int j0, int i1, int j1) const {
    return get(i1, j1) - get(i0, j1) - get(i1, j0) + get(i0, j0);
  }

 private:
  int& at(int i, int j) { return sum_[static_cast<std::size_t>(j) * (nx_ + 1) + i]; }
  [[nodiscard]] int get(int i, int j) const { return sum_[static_cast<std::size_t>(j) * (nx_ + 1) + i]; }
  int nx_;
  std::vector<int> sum_;
};

std::string Mm(double m) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", m * 1000);
  return text;
}

// The request's areas as world boxes; throws SpecError naming a bad one.
std::vector<Eigen::AlignedBox3d> AreaBoxes(const spec::DischargeDetectionRequest& request, double cell_m) {
  spec::DischargeDetectionRequest extent_only;
  extent_only.part_extent_m = request.part_extent_m;
  spec::ValidateOrThrow(extent_only);
  std::vector<Eigen::AlignedBox3d> boxes;
  for (std::size_t i = 0; i < request.areas.size(); ++i) {
    const std::string path = "areas[" + std::to_string(i) + "]";
    try {
      spec::ValidateOrThrow(request.areas[i]);
    } catch (const spec::SpecError& e) {
      throw e.Under(path);
    }
    boxes.emplace_back(spec::ToVector3(request.areas[i].start), spec::ToVector3(request.areas[i].end));
    const Eigen::Vector3d cells = boxes.back().sizes() / cell_m;
    if (cells.x() * cells.y() > 16e6) {
      throw spec::SpecError(path, "too large for " + Mm(cell_m) + " mm cells (over 16 million)");
    }
  }
  return boxes;
}

}  // namespace

void DischargeOptions::Validate() const {
  if (!(std::isfinite(cell_m) && cell_m >= 5e-4 && cell_m <= 0.05)) {
    throw spec::SpecError("cell_m", "must be in [0.0005, 0.05] m");
  }
  if (!(std::isfinite(floor_tolerance_m) && floor_tolerance_m >= 0)) {
    throw spec::SpecError("floor_tolerance_m", "must be >= 0");
  }
  if (!(std::isfinite(clearance_m) && clearance_m >= 0)) throw spec::SpecError("clearance_m", "must be >= 0");
  if (!(std::isfinite(confident_margin_m) && confident_margin_m > 0)) {
    throw spec::SpecError("confident_margin_m", "must be positive");
  }
  if (max_candidates < 1) throw spec::SpecError("max_candidates", "must be at least 1");
  const spec::CrsLayout* layout = spec::FindCrs(position_crs);
  if (layout == nullptr || !layout->for_positions) {
    throw spec::SpecError("position_crs", "crsId " + std::to_string(position_crs) + " is not a position layout");
  }
}

PartFootprint PartFootprint::OfMesh(const geometry::TriangleMesh& mesh) {
  if (mesh.vertices.empty()) throw spec::SpecError("part", "the mesh is empty");
  const Eigen::AlignedBox3d box = mesh.BoundingBox();
  PartFootprint f;
  f.size_m = box.sizes().head<2>();
  f.height_m = box.sizes().z();
  f.origin_offset_m = -Eigen::Vector3d(box.center().x(), box.center().y(), box.min().z());
  return f;
}

HeightMapDischargeDetector::HeightMapDischargeDetector(sensor::DepthSource* source, PartFootprint part,
                                                       DischargeOptions options)
    : source_(source), options_(options) {
  if (source_ == nullptr) throw spec::SpecError("source", "no depth source");
  options_.Validate();
  SetPart(part);
}

void HeightMapDischargeDetector::SetPart(PartFootprint part) {
  if (!(part.size_m.allFinite() && part.size_m.minCoeff() > 0 && std::isfinite(part.height_m) &&
        part.height_m > 0)) {
    throw spec::SpecError("part", "the footprint needs positive, finite extents");
  }
  part_ = part;
}

spec::DischargeDetectionResult HeightMapDischargeDetector::DetectDischargePosition(
    const spec::DischargeDetectionRequest& request, const spec::StopCondition& stop) {
  (void)AreaBoxes(request, options_.cell_m);  // Refuse a bad request before capturing.
  const sensor::StampedDepthFrame frame = source_->Capture(stop);
  return Detect(request, frame);
}

spec::DischargeDetectionResult HeightMapDischargeDetector::Detect(const spec::DischargeDetectionRequest& request,
                                                                  const sensor::StampedDepthFrame& frame) const {
  const std::vector<Eigen::AlignedBox3d> boxes = AreaBoxes(request, options_.cell_m);
  const geometry::DepthImage& depth = frame.depth;
  const geometry::PinholeIntrinsics& K = frame.K;
  if (depth.width != K.width || depth.height != K.height ||
      depth.depth.size() != static_cast<std::size_t>(K.width) * static_cast<std::size_t>(K.height)) {
    throw spec::SpecError("frame", "depth image and intrinsics disagree in size");
  }
  const Eigen::Isometry3d X_SW = frame.X_WS.inverse();
  // The held part as the request gives it, else the detector's own footprint.
  PartFootprint part = part_;
  if (request.part_extent_m.size() == 3) {
    part.size_m = Eigen::Vector2d(request.part_extent_m[0], request.part_extent_m[1]);
    part.height_m = request.part_extent_m[2];
    part.origin_offset_m = Eigen::Vector3d::Zero();
  }
  const double c = options_.cell_m;

  spec::DischargeDetectionResult result;
  result.work_command_id = request.work_command_id;
  last_report_.clear();
  for (std::size_t a = 0; a < boxes.size(); ++a) {
    const Eigen::AlignedBox3d& box = boxes[a];
    DischargeAreaReport report;
    report.area_index = a;
    const int nx = std::max(1, static_cast<int>(std::floor(box.sizes().x() / c)));
    const int ny = std::max(1, static_cast<int>(std::floor(box.sizes().y() / c)));
    const double floor_z = box.min().z();

    // The pixels that can see into the area: its corners' projections.
    Eigen::AlignedBox2d roi;
    bool behind = false;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d p = X_SW * box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k));
      if (p.z() <= 1e-6) {
        behind = true;
        break;
      }
      roi.extend(K.Project(p));
    }
    const int u0 = behind ? 0 : std::max(0, static_cast<int>(std::floor(roi.min().x())));
    const int v0 = behind ? 0 : std::max(0, static_cast<int>(std::floor(roi.min().y())));
    const int u1 = behind ? K.width : std::min(K.width, static_cast<int>(std::ceil(roi.max().x())) + 1);
    const int v1 = behind ? K.height : std::min(K.height, static_cast<int>(std::ceil(roi.max().y())) + 1);

    // Height map: the highest point over each cell (below-floor noise counts as floor).
    constexpr float kUnmeasured = -std::numeric_limits<float>::infinity();
    std::vector<float> height(static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny), kUnmeasured);
    const Eigen::AlignedBox3d catchment(box.min() - Eigen::Vector3d(0, 0, 0.01), box.max());
    std::size_t measured = 0;
    for (int v = v0; v < v1; ++v) {
      for (int u = u0; u < u1; ++u) {
        const float z = depth.at(u, v);
        if (!(std::isfinite(z) && z > 0)) continue;
        const Eigen::Vector3d p = frame.X_WS * K.Unproject(u, v, z);
        if (!catchment.contains(p)) continue;
        const int i = std::min(nx - 1, static_cast<int>((p.x() - box.min().x()) / c));
        const int j = std::min(ny - 1, static_cast<int>((p.y() - box.min().y()) / c));
        float& h = height[static_cast<std::size_t>(j) * nx + i];
        h = std::max(h, static_cast<float>(p.z() - floor_z));
        ++measured;
      }
    }
    std::vector<std::uint8_t> occupied(height.size());
    for (std::size_t k = 0; k < height.size(); ++k) {
      occupied[k] = height[k] == kUnmeasured || height[k] > options_.floor_tolerance_m;
    }
    // Unmeasured cells are free only where they are a shadow of something seen (see the file
    // comment): walking from the cell towards the camera (or the projector) over the map, the
    // line of sight from the cell's floor to it passes under a measured surface; and walking
    // away from it through the shadow, the floor comes before anything higher.
    struct Source {
      Eigen::Vector2d nadir;  // m, floor coordinates relative to the area's start corner
      double height;          // above the floor, m
    };
    std::vector<Source> sources;
    auto add_source = [&](const Eigen::Vector3d& p_W) {
      if (p_W.z() - floor_z > 0.05) sources.push_back({(p_W - box.min()).head<2>(), p_W.z() - floor_z});
    };
    add_source(frame.X_WS.translation());
    if (options_.projector_S) add_source(frame.X_WS * *options_.projector_S);
    float highest = 0;
    for (float hc : height) highest = std::max(highest, hc);
    auto cell_height = [&](const Eigen::Vector2d& p) -> std::optional<float> {  // nullopt: outside
      const int i = static_cast<int>(std::floor(p.x() / c)), j = static_cast<int>(std::floor(p.y() / c));
      if (i < 0 || j < 0 || i >= nx || j >= ny) return std::nullopt;
      return height[static_cast<std::size_t>(j) * nx + i];
    };
    report.cells.assign(height.size(), DischargeAreaReport::kFloor);
    for (int k = 0; k < nx * ny; ++k) {
      if (height[static_cast<std::size_t>(k)] != kUnmeasured) continue;
      const Eigen::Vector2d p((k % nx + 0.5) * c, (k / nx + 0.5) * c);
      bool free = false;
      for (const Source& src : sources) {
        const Eigen::Vector2d to = src.nadir - p;
        const double distance = to.norm();
        if (distance < c) continue;  // Straight below the source: no shadow direction.
        const Eigen::Vector2d dir = to / distance;
        const double reach = std::min(distance, highest * distance / src.height + c);  // Beyond it the sight line is higher than anything.
        bool occluded = false;
        for (double t = 0.5 * c; t <= reach && !occluded; t += 0.5 * c) {
          const auto hc = cell_height(p + t * dir);
          if (!hc) break;
          occluded = *hc != kUnmeasured && *hc >= t * src.height / distance - options_.floor_tolerance_m;
        }
        if (!occluded) continue;
        bool floor_beyond = false;
        for (double t = 0.5 * c; t <= reach + c; t += 0.5 * c) {
          const auto hc = cell_height(p - t * dir);
          if (!hc) break;
          if (*hc == kUnmeasured) continue;
          floor_beyond = *hc <= options_.floor_tolerance_m;
          break;
        }
        free = floor_beyond;
        if (free) break;
      }
      occupied[static_cast<std::size_t>(k)] = free ? 0 : 1;
      report.cells[static_cast<std::size_t>(k)] = free ? DischargeAreaReport::kShadow : DischargeAreaReport::kUnseen;
    }
    report.nx = nx;
    report.ny = ny;
    for (std::size_t k = 0; k < height.size(); ++k) {
      if (height[k] != kUnmeasured && height[k] > options_.floor_tolerance_m) report.cells[k] = DischargeAreaReport::kHigh;
    }
    std::size_t occupied_cells = 0;
    for (std::uint8_t o : occupied) occupied_cells += o;
    report.occupied_share = static_cast<double>(occupied_cells) / static_cast<double>(height.size());

    // Footprints in fill order; each found place is blocked for the next.
    const double grown_x = part.size_m.x() + 2 * options_.clearance_m;
    const double grown_y = part.size_m.y() + 2 * options_.clearance_m;
    const std::array<std::pair<int, int>, 2> shapes = {
        std::make_pair(static_cast<int>(std::ceil(grown_x / c - 1e-9)), static_cast<int>(std::ceil(grown_y / c - 1e-9))),
        std::make_pair(static_cast<int>(std::ceil(grown_y / c - 1e-9)), static_cast<int>(std::ceil(grown_x / c - 1e-9)))};
    const int extra_max = static_cast<int>(std::ceil(options_.confident_margin_m / c));
    while (static_cast<int>(result.candidates.size()) < options_.max_candidates) {
      const Integral integral(occupied, nx, ny);
      bool found = false;
      for (int j = 0; j < ny && !found; ++j) {
        for (int i = 0; i < nx && !found; ++i) {
          for (int o = 0; o < 2 && !found; ++o) {
            const auto [kx, ky] = shapes[static_cast<std::size_t>(o)];
            if (i + kx > nx || j + ky > ny || integral.Count(i, j, i + kx, j + ky) != 0) continue;
            found = true;
            // The free margin beyond the clearance, for the confidence.
            int extra = 0;
            while (extra < extra_max && i - extra - 1 >= 0 && j - extra - 1 >= 0 && i + kx + extra + 1 <= nx &&
                   j + ky + extra + 1 <= ny &&
                   integral.Count(i - extra - 1, j - extra - 1, i + kx + extra + 1, j + ky + extra + 1) == 0) {
              ++extra;
            }
            const Eigen::Vector2d footprint = o == 0 ? part.size_m : Eigen::Vector2d(part.size_m.y(), part.size_m.x());
            const Eigen::Vector2d centre(box.min().x() + (i + 0.5 * kx) * c, box.min().y() + (j + 0.5 * ky) * c);
            const Eigen::AlignedBox3d place_W(
                Eigen::Vector3d(centre.x() - footprint.x() / 2, centre.y() - footprint.y() / 2, floor_z),
                Eigen::Vector3d(centre.x() + footprint.x() / 2, centre.y() + footprint.y() / 2, floor_z + part.height_m));
            Eigen::AlignedBox3d place_S;
            for (int k = 0; k < 8; ++k) {
              place_S.extend(X_SW * place_W.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k)));
            }
            spec::DischargeCandidate candidate;
            static_cast<spec::Position&>(candidate.area.start) = spec::FromVector3(place_S.min(), options_.position_crs);
            static_cast<spec::Position&>(candidate.area.end) = spec::FromVector3(place_S.max(), options_.position_crs);
            const double margin = std::min(extra * c, options_.confident_margin_m);
            candidate.confidence = (options_.clearance_m + margin) / (options_.clearance_m + options_.confident_margin_m);
            result.candidates.push_back(candidate);
            ++report.candidates;
            for (int jj = j; jj < j + ky; ++jj) {
              std::fill_n(occupied.begin() + static_cast<std::ptrdiff_t>(jj) * nx + i, kx, std::uint8_t{1});
              std::fill_n(report.cells.begin() + static_cast<std::ptrdiff_t>(jj) * nx + i, kx,
                          std::uint8_t{DischargeAreaReport::kPlaced});
            }
          }
        }
      }
      if (!found) break;
    }
    if (report.candidates == 0) {
      if (measured == 0) {
        report.reason = "nothing measured inside the area (not in the sensor's view, or hidden)";
      } else {
        char text[200];
        std::snprintf(text, sizeof text, "no free place for a %s x %s mm footprint with %s mm clearance (%.0f%% of the floor occupied or unseen)",
                      Mm(part.size_m.x()).c_str(), Mm(part.size_m.y()).c_str(), Mm(options_.clearance_m).c_str(),
                      100 * report.occupied_share);
        report.reason = text;
      }
    }
    last_report_.push_back(report);
    if (static_cast<int>(result.candidates.size()) >= options_.max_candidates) break;
  }
  return result;
}

Eigen::AlignedBox3d CandidateBoxInWorld(const spec::DischargeCandidate& candidate, const Eigen::Isometry3d& X_WS) {
  const Eigen::AlignedBox3d box_S(spec::ToVector3(candidate.area.start), spec::ToVector3(candidate.area.end));
  Eigen::AlignedBox3d box_W;
  for (int k = 0; k < 8; ++k) box_W.extend(X_WS * box_S.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k)));
  return box_W;
}

}  // namespace binpick::subsystems
