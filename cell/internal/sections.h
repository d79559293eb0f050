#pragma once
/// @file
/// The section readers of a cell file, one per section, on its parsed root. Each throws
/// spec::SpecError naming the file and the field.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "binpick/cell/cell_file.h"

namespace binpick::cell::internal {

/// "grippers" (empty when absent).
std::vector<grasp::Gripper> ReadGrippers(const nlohmann::json& root, const std::string& file);
/// "robot" and "cell"; the robot's gripper from `grippers`.
planning::PlanningCell ReadPlanningCell(const nlohmann::json& root, const std::string& file,
                                        const std::vector<grasp::Gripper>& grippers);
/// "work_types"; each entry's gripper must be among `grippers`.
std::vector<WorkTypeEntry> ReadWorkTypes(const nlohmann::json& root, const std::string& file,
                                         const std::vector<grasp::Gripper>& grippers);
/// A "detection" object into `p` (the fields it has over the ones `p` holds).
void ReadDetection(const nlohmann::json& j, const std::string& file, const std::string& path,
                   perception::PoseEstimationParams& p);

}  // namespace binpick::cell::internal
