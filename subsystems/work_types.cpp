#include "binpick/subsystems/work_types.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "binpick/module/spec/error.h"
#include "binpick/perception/normals.h"

namespace binpick::subsystems {

namespace fs = std::filesystem;
using spec::SpecError;

WorkType MakeWorkType(spec::WorkTypeId id, const std::string& name, const std::string& mesh_path,
                      geometry::LengthUnit unit, const perception::PoseEstimationParams& detection, bool find_symmetries) {
  detection.Validate();
  WorkType type;
  type.id = id;
  type.name = name;
  type.mesh_path = mesh_path;
  type.unit = unit;
  type.mesh = geometry::LoadMesh(mesh_path, unit);
  if (find_symmetries) {
    type.symmetries = perception::DetectSymmetries(type.mesh);
    type.symmetries_detected = true;
  }
  type.detection = detection;
  return type;
}

WorkType MakeWorkTypeFromCloud(spec::WorkTypeId id, const std::string& name, const std::string& cloud_path,
                               geometry::LengthUnit unit, const perception::PoseEstimationParams& detection) {
  detection.Validate();
  WorkType type;
  type.id = id;
  type.name = name;
  type.mesh_path = cloud_path;
  type.unit = unit;
  geometry::PointCloud cloud = geometry::InMetres(geometry::ReadCloud(cloud_path, geometry::NanPolicy::kDrop), unit);
  if (!cloud.has_normals()) {
    Eigen::AlignedBox3f box;
    for (const auto& p : cloud.points) box.extend(p);
    // Turned towards the sensor: the file's VIEWPOINT (the origin without one).
    perception::EstimateNormals(cloud, 0.03 * box.diagonal().norm(), cloud.X_CS.translation().cast<float>());
  }
  perception::DropPointsWithoutNormals(cloud);
  if (cloud.size() < 10) throw geometry::GeometryError(cloud_path, "fewer than 10 points with a normal");
  type.model_cloud = std::move(cloud);
  type.detection = detection;
  return type;
}

std::string DefaultCacheDir() {
  if (const char* dir = std::getenv("BINPICK_CACHE_DIR")) return dir;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg != nullptr && *xdg != '\0') {
    return (fs::path(xdg) / "binpick").string();
  }
  if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0') {
    return (fs::path(home) / ".cache" / "binpick").string();
  }
  return {};
}

WorkTypeDatabase::WorkTypeDatabase(std::string cache_dir) : cache_dir_(std::move(cache_dir)) {}

void WorkTypeDatabase::Add(WorkType type) {
  const spec::WorkTypeId id = type.id;
  if (types_.count(id) != 0) throw SpecError("work_types", "duplicate work type id " + std::to_string(id));
  types_.emplace(id, std::move(type));
}

std::vector<spec::WorkTypeId> WorkTypeDatabase::ids() const {
  std::vector<spec::WorkTypeId> out;
  for (const auto& [id, type] : types_) out.push_back(id);
  return out;
}

const WorkType& WorkTypeDatabase::Get(spec::WorkTypeId id) const {
  const auto it = types_.find(id);
  if (it == types_.end()) {
    std::string known;
    for (const auto& [k, type] : types_) known += (known.empty() ? "" : ", ") + std::to_string(k);
    throw SpecError("work_type_id", "unknown work type id " + std::to_string(id) + " (known: " +
                                        (known.empty() ? "none" : known) + ")");
  }
  return it->second;
}

const perception::PoseEstimator& WorkTypeDatabase::Estimator(spec::WorkTypeId id) const {
  const WorkType& type = Get(id);
  std::lock_guard<std::mutex> lock(*mutex_);
  if (const auto it = estimators_.find(id); it != estimators_.end()) return *it->second;
  const auto t0 = std::chrono::steady_clock::now();
  const bool from_cloud = type.mesh.triangles.empty();
  const std::uint64_t key = from_cloud ? perception::PoseEstimator::CacheKey(type.model_cloud, type.detection)
                                       : perception::PoseEstimator::CacheKey(type.mesh, type.detection);
  ModelSource source;
  std::shared_ptr<const perception::PoseEstimator> estimator;
  if (!cache_dir_.empty()) {
    char name[40];
    std::snprintf(name, sizeof name, "ppf_%016llx.bin", static_cast<unsigned long long>(key));
    source.path = (fs::path(cache_dir_) / name).string();
    estimator = perception::PoseEstimator::Load(source.path, key);
    source.from_cache = estimator != nullptr;
  }
  if (!estimator) {
    estimator = from_cloud ? std::make_shared<perception::PoseEstimator>(type.model_cloud, type.detection)
                           : std::make_shared<perception::PoseEstimator>(type.mesh, type.detection);
    if (!source.path.empty()) {
      // A cache that cannot be written costs time, not correctness.
      std::error_code ec;
      fs::create_directories(cache_dir_, ec);
      try {
        estimator->Save(source.path, key);
      } catch (const geometry::GeometryError&) {
        source.path.clear();
      }
    }
  }
  source.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  sources_[id] = source;
  return *estimators_.emplace(id, std::move(estimator)).first->second;
}

WorkTypeDatabase::ModelSource WorkTypeDatabase::model_source(spec::WorkTypeId id) const {
  std::lock_guard<std::mutex> lock(*mutex_);
  const auto it = sources_.find(id);
  return it == sources_.end() ? ModelSource{} : it->second;
}

WorkType MakeWorkType(const cell::WorkTypeEntry& entry) {
  // The file's symmetries when it gives them, else found from the mesh.
  WorkType type = MakeWorkType(entry.id, entry.name, entry.mesh_path, entry.unit, entry.detection, !entry.symmetries);
  if (entry.symmetries) type.symmetries = *entry.symmetries;
  type.gripper = entry.gripper;
  type.grasps = entry.grasps;
  return type;
}

WorkTypeDatabase WorkTypeDatabase::FromCell(const cell::CellFile& file, std::string cache_dir) {
  WorkTypeDatabase db(std::move(cache_dir));
  for (const cell::WorkTypeEntry& entry : file.work_types()) db.Add(MakeWorkType(entry));
  return db;
}

}  // namespace binpick::subsystems
