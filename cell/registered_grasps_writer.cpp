#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "binpick/cell/cell_file.h"
#include "binpick/cell/internal/fields.h"
#include "binpick/module/spec/error.h"

namespace binpick::cell {

namespace fs = std::filesystem;

namespace {

// JSON as people write cell files: objects indented, arrays of numbers (and short arrays) on
// one line.
template <class Json>
void WriteReadable(std::ostream& out, const Json& j, int indent) {
  const std::string pad(static_cast<std::size_t>(indent), ' ');
  const std::string inner(static_cast<std::size_t>(indent + 2), ' ');
  if (j.is_object() && !j.empty()) {
    out << "{\n";
    std::size_t i = 0;
    for (auto it = j.begin(); it != j.end(); ++it, ++i) {
      out << inner << Json(it.key()).dump() << ": ";
      WriteReadable(out, it.value(), indent + 2);
      out << (i + 1 < j.size() ? ",\n" : "\n");
    }
    out << pad << "}";
  } else if (j.is_array() && !j.empty() &&
             !std::all_of(j.begin(), j.end(), [](const Json& e) { return e.is_primitive(); })) {
    out << "[\n";
    for (std::size_t i = 0; i < j.size(); ++i) {
      out << inner;
      WriteReadable(out, j[i], indent + 2);
      out << (i + 1 < j.size() ? ",\n" : "\n");
    }
    out << pad << "]";
  } else {
    out << j.dump();
  }
}

nlohmann::ordered_json RigidJson(const Eigen::Isometry3d& X) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) a.push_back(c < 3 ? X.linear()(r, c) : X.translation()[r]);
  }
  return a;
}

}  // namespace

void WriteRegisteredGrasps(const std::string& file, spec::WorkTypeId id, const std::string& gripper_name,
                           const std::vector<grasp::RegisteredGrasp>& grasps) {
  using ojson = nlohmann::ordered_json;  // Keeps the file's key order.
  (void)internal::ReadRoot(file);      // Readable JSON object, or a clear error.
  ojson root;
  {
    std::ifstream in(file);
    root = ojson::parse(in);
  }
  if (!root.contains("work_types") || !root["work_types"].is_array()) internal::Fail(file, "work_types", "missing or not an array");
  ojson* entry = nullptr;
  for (ojson& t : root["work_types"]) {
    if (t.is_object() && t.contains("id") && t["id"].is_number_unsigned() && t["id"].get<spec::WorkTypeId>() == id) entry = &t;
  }
  if (entry == nullptr) internal::Fail(file, "work_types", "no work type with id " + std::to_string(id));
  if (gripper_name.empty()) internal::Fail(file, "grippers", "a gripper name must not be empty");
  ojson list = ojson::array();
  for (const auto& g : grasps) {
    if (!(g.X_OG.matrix().allFinite() && std::isfinite(g.opening_m) && std::isfinite(g.quality))) {
      throw spec::SpecError("grasps", "a grasp to write is not finite");
    }
    list.push_back({{"X_OG", RigidJson(g.X_OG)}, {"opening_m", g.opening_m}, {"quality", g.quality}});
  }
  if (!entry->contains("grasps") || !(*entry)["grasps"].is_object()) (*entry)["grasps"] = ojson::object();
  (*entry)["grasps"][gripper_name] = std::move(list);
  const std::string temp = file + ".tmp";
  {
    std::ofstream out(temp);
    if (!out) internal::Fail(file, "", "cannot write " + temp);
    WriteReadable(out, root, 0);
    out << "\n";
    if (!out) internal::Fail(file, "", "write failed: " + temp);
  }
  std::error_code ec;
  fs::rename(temp, file, ec);
  if (ec) internal::Fail(file, "", "cannot replace the file: " + ec.message());
}

}  // namespace binpick::cell
