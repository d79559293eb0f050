#include "binpick/cell/cell_file.h"

#include "binpick/cell/internal/fields.h"
#include "binpick/cell/internal/sections.h"
#include "binpick/module/spec/error.h"

namespace binpick::cell {

CellFile CellFile::Read(const std::string& path) {
  const nlohmann::json root = internal::ReadRoot(path);
  // Grippers first: the robot and the work types name them.
  CellFile out;
  out.path_ = path;
  out.grippers_ = internal::ReadGrippers(root, path);
  if (root.contains("robot") || root.contains("cell")) {
    out.planning_cell_ = internal::ReadPlanningCell(root, path, out.grippers_);
  }
  if (root.contains("work_types")) out.work_types_ = internal::ReadWorkTypes(root, path, out.grippers_);
  return out;
}

const std::vector<WorkTypeEntry>& CellFile::work_types() const {
  if (!work_types_) internal::Fail(path_, "work_types", "missing");
  return *work_types_;
}

const planning::PlanningCell& CellFile::planning_cell() const {
  if (!planning_cell_) internal::Fail(path_, "robot", "missing");
  return *planning_cell_;
}

}  // namespace binpick::cell
