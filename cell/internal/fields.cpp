#include "binpick/cell/internal/fields.h"

#include <cmath>
#include <fstream>

#include "binpick/module/spec/error.h"

namespace binpick::cell::internal {

using nlohmann::json;
using spec::SpecError;

json ReadRoot(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw SpecError(file, "cannot open the cell file");
  json root;
  try {
    root = json::parse(in);
  } catch (const json::parse_error& e) {
    throw SpecError(file, std::string("not valid JSON: ") + e.what());
  }
  if (!root.is_object()) Fail(file, "", "the cell file must be a JSON object");
  return root;
}

void Fail(const std::string& file, const std::string& path, const std::string& message) {
  throw SpecError(path.empty() ? file : file + ": " + path, message);
}

void CheckKeys(const json& j, const std::string& file, const std::string& path, const std::set<std::string>& allowed) {
  if (!j.is_object()) Fail(file, path, "must be an object");
  for (const auto& [key, value] : j.items()) {
    if (allowed.count(key) == 0) Fail(file, path + "." + key, "unknown key");
  }
}

double Number(const json& j, const std::string& file, const std::string& path) {
  if (!j.is_number()) Fail(file, path, "must be a number, is " + j.dump());
  const double x = j.get<double>();
  if (!std::isfinite(x)) Fail(file, path, "must be finite");
  return x;
}

int Integer(const json& j, const std::string& file, const std::string& path) {
  if (!j.is_number_integer()) Fail(file, path, "must be an integer, is " + j.dump());
  return j.get<int>();
}

std::string String(const json& j, const std::string& file, const std::string& path) {
  if (!j.is_string()) Fail(file, path, "must be a string, is " + j.dump());
  return j.get<std::string>();
}

std::vector<double> Numbers(const json& j, const std::string& file, const std::string& path, std::size_t n) {
  if (!j.is_array() || j.size() != n) Fail(file, path, "must be an array of " + std::to_string(n) + " numbers");
  std::vector<double> out;
  for (std::size_t i = 0; i < n; ++i) out.push_back(Number(j[i], file, path + "[" + std::to_string(i) + "]"));
  return out;
}

Eigen::Isometry3d Rigid(const json& j, const std::string& file, const std::string& path) {
  const std::vector<double> v = Numbers(j, file, path, 12);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = v[static_cast<std::size_t>(r * 4 + c)];
    X.translation()(r) = v[static_cast<std::size_t>(r * 4 + 3)];
  }
  const Eigen::Matrix3d R = X.linear();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0) {
    Fail(file, path, "is not a rotation (R^T R != I or det R < 0)");
  }
  return X;
}

}  // namespace binpick::cell::internal
