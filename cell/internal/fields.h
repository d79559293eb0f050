#pragma once
/// @file
/// Strict readers for the fields of a cell file, for the section readers of this package.
/// Every failure is a SpecError whose path names the file and the field, e.g.
/// `cell.json: grippers[0].stroke_m: must be a number, is "85"`.

#include <set>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

namespace binpick::cell::internal {

/// The parsed root object of `file`. Throws SpecError when it cannot be read, is not JSON or is
/// not an object.
nlohmann::json ReadRoot(const std::string& file);

/// Throws SpecError("<file>: <path>", message).
[[noreturn]] void Fail(const std::string& file, const std::string& path, const std::string& message);

/// `j` must be an object whose keys are all in `allowed`.
void CheckKeys(const nlohmann::json& j, const std::string& file, const std::string& path,
               const std::set<std::string>& allowed);

/// A finite number.
double Number(const nlohmann::json& j, const std::string& file, const std::string& path);
/// An integer (JSON integer, not 2.0).
int Integer(const nlohmann::json& j, const std::string& file, const std::string& path);
/// A string.
std::string String(const nlohmann::json& j, const std::string& file, const std::string& path);
/// An array of exactly n finite numbers.
std::vector<double> Numbers(const nlohmann::json& j, const std::string& file, const std::string& path, std::size_t n);
/// A rigid transform as 12 numbers, the top three rows of the 4x4 matrix row by row (R | t);
/// R must be a rotation to 1e-6.
Eigen::Isometry3d Rigid(const nlohmann::json& j, const std::string& file, const std::string& path);

}  // namespace binpick::cell::internal
