#include "binpick/datasets/bop.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "binpick/geometry/errors.h"

namespace binpick::datasets {

namespace fs = std::filesystem;
using geometry::GeometryError;
using Json = nlohmann::ordered_json;

namespace {

std::string Id6(int id) {
  char buffer[16];
  std::snprintf(buffer, sizeof(buffer), "%06d", id);
  return buffer;
}

std::string SceneDir(const std::string& dir, const std::string& split, int scene_id) {
  return (fs::path(dir) / split / Id6(scene_id)).string();
}

void MakeDirs(const fs::path& path) {
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec) throw GeometryError(path.string(), "cannot create directory: " + ec.message());
}

void WriteJson(const fs::path& path, const Json& json) {
  std::ofstream out(path);
  if (!out) throw GeometryError(path.string(), "cannot open file for writing");
  out << json.dump(2) << "\n";
  if (!out) throw GeometryError(path.string(), "write failed");
}

Json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw GeometryError(path.string(), "cannot open file");
  try {
    return Json::parse(in);
  } catch (const Json::exception& e) {
    throw GeometryError(path.string(), std::string("not valid JSON: ") + e.what());
  }
}

// A JSON field of the expected kind, or a GeometryError naming file and field.
const Json& Field(const Json& object, const char* key, const fs::path& file, const std::string& where) {
  if (!object.is_object() || !object.contains(key)) {
    throw GeometryError(file.string(), where + ": missing \"" + key + "\"");
  }
  return object.at(key);
}

std::vector<double> Numbers(const Json& value, std::size_t n, const fs::path& file,
                            const std::string& where) {
  if (!value.is_array() || value.size() != n) {
    throw GeometryError(file.string(), where + ": expected " + std::to_string(n) + " numbers");
  }
  std::vector<double> out;
  for (const auto& v : value) {
    if (!v.is_number()) throw GeometryError(file.string(), where + ": not a number: " + v.dump());
    out.push_back(v.get<double>());
  }
  return out;
}

Json RowMajor(const Eigen::Matrix3d& R) {
  Json a = Json::array();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) a.push_back(R(r, c));
  }
  return a;
}

Json Millimetres(const Eigen::Vector3d& t_m) {
  return Json::array({t_m.x() * 1000.0, t_m.y() * 1000.0, t_m.z() * 1000.0});
}

Eigen::Isometry3d PoseFrom(const std::vector<double>& R, const std::vector<double>& t_mm) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = R[3 * r + c];
  }
  X.translation() = Eigen::Vector3d(t_mm[0], t_mm[1], t_mm[2]) / 1000.0;
  return X;
}

Json Box(const std::array<int, 4>& b) { return Json::array({b[0], b[1], b[2], b[3]}); }

void WriteMask(const fs::path& path, const std::vector<std::uint8_t>& mask, int w, int h) {
  cv::Mat image(h, w, CV_8UC1);
  for (int i = 0; i < w * h; ++i) image.data[i] = mask[static_cast<std::size_t>(i)] ? 255 : 0;
  if (!cv::imwrite(path.string(), image)) throw GeometryError(path.string(), "cannot write PNG");
}

std::vector<std::uint8_t> ReadMask(const fs::path& path, int w, int h) {
  const cv::Mat image = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (image.empty()) throw GeometryError(path.string(), "cannot read PNG");
  if (image.cols != w || image.rows != h || image.type() != CV_8UC1) {
    throw GeometryError(path.string(), "mask must be " + std::to_string(w) + "x" +
                                           std::to_string(h) + " 8-bit grey");
  }
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(w) * h);
  for (int i = 0; i < w * h; ++i) mask[static_cast<std::size_t>(i)] = image.data[i] != 0;
  return mask;
}

}  // namespace

BopModelInfo ModelInfoOf(const geometry::TriangleMesh& mesh, int obj_id) {
  BopModelInfo info;
  info.obj_id = obj_id;
  info.diameter_m = mesh.Diameter();
  const auto box = mesh.BoundingBox();
  info.min_m = box.min();
  info.size_m = box.sizes();
  return info;
}

void WriteBopCamera(const std::string& dir, const geometry::PinholeIntrinsics& K,
                    double depth_scale_mm) {
  MakeDirs(dir);
  Json j;
  j["cx"] = K.cx;
  j["cy"] = K.cy;
  j["depth_scale"] = depth_scale_mm;
  j["fx"] = K.fx;
  j["fy"] = K.fy;
  j["height"] = K.height;
  j["width"] = K.width;
  WriteJson(fs::path(dir) / "camera.json", j);
}

void WriteBopModel(const std::string& dir, const geometry::TriangleMesh& mesh,
                   const BopModelInfo& info) {
  const fs::path models = fs::path(dir) / "models";
  MakeDirs(models);
  geometry::WritePlyMesh((models / ("obj_" + Id6(info.obj_id) + ".ply")).string(), mesh, 1000.0);
  Json all = Json::object();
  const fs::path info_path = models / "models_info.json";
  if (fs::exists(info_path)) all = ReadJson(info_path);
  Json j;
  j["diameter"] = info.diameter_m * 1000.0;
  j["min_x"] = info.min_m.x() * 1000.0;
  j["min_y"] = info.min_m.y() * 1000.0;
  j["min_z"] = info.min_m.z() * 1000.0;
  j["size_x"] = info.size_m.x() * 1000.0;
  j["size_y"] = info.size_m.y() * 1000.0;
  j["size_z"] = info.size_m.z() * 1000.0;
  if (!info.symmetries_discrete.empty()) {
    Json list = Json::array();
    for (const auto& S : info.symmetries_discrete) {
      // BOP: a 4x4 row-major matrix with the translation in mm.
      Json m = Json::array();
      for (int r = 0; r < 4; ++r) {
        for (int c = 0; c < 4; ++c) m.push_back(S.matrix()(r, c) * (c == 3 && r < 3 ? 1000.0 : 1.0));
      }
      list.push_back(m);
    }
    j["symmetries_discrete"] = list;
  }
  if (!info.symmetries_continuous.empty()) {
    Json list = Json::array();
    for (const auto& s : info.symmetries_continuous) {
      list.push_back({{"axis", {s.axis.x(), s.axis.y(), s.axis.z()}},
                      {"offset", Millimetres(s.offset_m)}});
    }
    j["symmetries_continuous"] = list;
  }
  all[std::to_string(info.obj_id)] = j;
  WriteJson(info_path, all);
}

std::optional<Eigen::AlignedBox3d> BinWorkArea(const BopScenery& scenery) {
  if (!scenery.bin_interior_m) return std::nullopt;
  Eigen::AlignedBox3d area = *scenery.bin_interior_m;
  area.min().z() -= 0.01;
  return area;
}

void WriteBopScenery(const std::string& dir, const BopScenery& scenery) {
  MakeDirs(dir);
  Json j;
  j["name"] = scenery.name;
  j["boxes"] = Json::array();
  for (const auto& b : scenery.boxes) {
    if (!(b.centre_m.allFinite() && b.size_m.allFinite() && b.size_m.minCoeff() > 0)) {
      throw GeometryError(dir + "/scenery.json", "a box needs a finite centre and positive sizes");
    }
    j["boxes"].push_back({{"centre", Millimetres(b.centre_m)}, {"size", Millimetres(b.size_m)}});
  }
  if (scenery.bin_interior_m) {
    j["bin_interior"] = {{"min", Millimetres(scenery.bin_interior_m->min())},
                         {"max", Millimetres(scenery.bin_interior_m->max())}};
  }
  WriteJson(fs::path(dir) / "scenery.json", j);
}

std::optional<BopScenery> ReadBopScenery(const std::string& dir) {
  const fs::path path = fs::path(dir) / "scenery.json";
  if (!fs::exists(path)) return std::nullopt;
  const Json j = ReadJson(path);
  const auto vec = [&](const Json& v, const std::string& where) -> Eigen::Vector3d {
    const auto n = Numbers(v, 3, path, where);
    return Eigen::Vector3d(n[0], n[1], n[2]) / 1000.0;
  };
  BopScenery scenery;
  const Json& name = Field(j, "name", path, "scenery");
  if (!name.is_string()) throw GeometryError(path.string(), "name: not a string");
  scenery.name = name.get<std::string>();
  const Json& boxes = Field(j, "boxes", path, "scenery");
  if (!boxes.is_array()) throw GeometryError(path.string(), "boxes: not an array");
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const std::string where = "boxes[" + std::to_string(i) + "]";
    BopScenery::Box b{vec(Field(boxes[i], "centre", path, where), where + ".centre"),
                      vec(Field(boxes[i], "size", path, where), where + ".size")};
    if (!(b.size_m.minCoeff() > 0)) throw GeometryError(path.string(), where + ".size: must be positive");
    scenery.boxes.push_back(b);
  }
  if (j.contains("bin_interior")) {
    const Json& in = j["bin_interior"];
    const Eigen::Vector3d lo = vec(Field(in, "min", path, "bin_interior"), "bin_interior.min");
    const Eigen::Vector3d hi = vec(Field(in, "max", path, "bin_interior"), "bin_interior.max");
    if (!(lo.array() < hi.array()).all()) throw GeometryError(path.string(), "bin_interior: min must be below max");
    scenery.bin_interior_m = Eigen::AlignedBox3d(lo, hi);
  }
  return scenery;
}

std::vector<BopModelInfo> ReadBopModelsInfo(const std::string& dir) {
  const fs::path path = fs::path(dir) / "models" / "models_info.json";
  const Json all = ReadJson(path);
  std::vector<BopModelInfo> out;
  for (auto it = all.begin(); it != all.end(); ++it) {
    BopModelInfo info;
    try {
      info.obj_id = std::stoi(it.key());
    } catch (const std::exception&) {
      throw GeometryError(path.string(), "object key \"" + it.key() + "\" is not an integer");
    }
    const std::string where = "object " + it.key();
    const Json& j = it.value();
    info.diameter_m = Field(j, "diameter", path, where).get<double>() / 1000.0;
    info.min_m = Eigen::Vector3d(Field(j, "min_x", path, where).get<double>(),
                                 Field(j, "min_y", path, where).get<double>(),
                                 Field(j, "min_z", path, where).get<double>()) / 1000.0;
    info.size_m = Eigen::Vector3d(Field(j, "size_x", path, where).get<double>(),
                                  Field(j, "size_y", path, where).get<double>(),
                                  Field(j, "size_z", path, where).get<double>()) / 1000.0;
    if (j.contains("symmetries_discrete")) {
      for (const auto& m : j["symmetries_discrete"]) {
        const auto v = Numbers(m, 16, path, where + ".symmetries_discrete");
        Eigen::Isometry3d S = Eigen::Isometry3d::Identity();
        for (int r = 0; r < 3; ++r) {
          for (int c = 0; c < 3; ++c) S.linear()(r, c) = v[4 * r + c];
          S.translation()[r] = v[4 * r + 3] / 1000.0;
        }
        info.symmetries_discrete.push_back(S);
      }
    }
    if (j.contains("symmetries_continuous")) {
      for (const auto& s : j["symmetries_continuous"]) {
        const auto axis = Numbers(Field(s, "axis", path, where), 3, path, where + ".axis");
        const auto offset = Numbers(Field(s, "offset", path, where), 3, path, where + ".offset");
        info.symmetries_continuous.push_back(
            {Eigen::Vector3d(axis[0], axis[1], axis[2]),
             Eigen::Vector3d(offset[0], offset[1], offset[2]) / 1000.0});
      }
    }
    out.push_back(info);
  }
  return out;
}

void WriteBopScene(const std::string& dir, const std::string& split, const BopScene& scene) {
  const fs::path root = SceneDir(dir, split, scene.scene_id);
  MakeDirs(root / "depth");
  MakeDirs(root / "mask");
  MakeDirs(root / "mask_visib");
  Json camera = Json::object(), gt = Json::object(), info = Json::object();
  for (const auto& image : scene.images) {
    const std::string key = std::to_string(image.im_id);
    const auto& K = image.K;
    camera[key] = {{"cam_K", RowMajor(K.K())},
                   {"cam_R_w2c", RowMajor(image.X_CW.linear())},
                   {"cam_t_w2c", Millimetres(image.X_CW.translation())},
                   {"depth_scale", image.depth_scale_mm},
                   {"width", K.width},
                   {"height", K.height}};
    if (image.p_CProjector) camera[key]["projector_t"] = Millimetres(*image.p_CProjector);
    Json gts = Json::array(), infos = Json::array();
    for (std::size_t g = 0; g < image.gt.size(); ++g) {
      gts.push_back({{"cam_R_m2c", RowMajor(image.gt[g].X_CO.linear())},
                     {"cam_t_m2c", Millimetres(image.gt[g].X_CO.translation())},
                     {"obj_id", image.gt[g].obj_id}});
      const auto& gi = image.gt_info[g];
      infos.push_back({{"bbox_obj", Box(gi.bbox_obj)},
                       {"bbox_visib", Box(gi.bbox_visib)},
                       {"px_count_all", gi.px_count_all},
                       {"px_count_valid", gi.px_count_valid},
                       {"px_count_visib", gi.px_count_visib},
                       {"visib_fract", gi.visib_fract}});
      const std::string mask_name = Id6(image.im_id) + "_" + Id6(static_cast<int>(g)) + ".png";
      WriteMask(root / "mask" / mask_name, image.masks[g], K.width, K.height);
      WriteMask(root / "mask_visib" / mask_name, image.masks_visib[g], K.width, K.height);
    }
    gt[key] = gts;
    info[key] = infos;
    cv::Mat depth(K.height, K.width, CV_16UC1);
    for (int v = 0; v < K.height; ++v) {
      for (int u = 0; u < K.width; ++u) {
        const double counts = std::round(image.depth.at(u, v) * 1000.0 / image.depth_scale_mm);
        depth.at<std::uint16_t>(v, u) =
            static_cast<std::uint16_t>(std::clamp(counts, 0.0, 65535.0));
      }
    }
    const fs::path depth_path = root / "depth" / (Id6(image.im_id) + ".png");
    if (!cv::imwrite(depth_path.string(), depth)) {
      throw GeometryError(depth_path.string(), "cannot write PNG");
    }
  }
  WriteJson(root / "scene_camera.json", camera);
  WriteJson(root / "scene_gt.json", gt);
  WriteJson(root / "scene_gt_info.json", info);
}

BopScene ReadBopScene(const std::string& dir, const std::string& split, int scene_id) {
  const fs::path root = SceneDir(dir, split, scene_id);
  const fs::path camera_path = root / "scene_camera.json";
  const fs::path gt_path = root / "scene_gt.json";
  const fs::path info_path = root / "scene_gt_info.json";
  const Json camera = ReadJson(camera_path);
  const Json gt = ReadJson(gt_path);
  const Json info = ReadJson(info_path);
  BopScene scene;
  scene.scene_id = scene_id;
  for (auto it = camera.begin(); it != camera.end(); ++it) {
    BopImage image;
    const std::string where = "image " + it.key();
    try {
      image.im_id = std::stoi(it.key());
    } catch (const std::exception&) {
      throw GeometryError(camera_path.string(), "image key \"" + it.key() + "\" is not an integer");
    }
    const Json& c = it.value();
    const auto K = Numbers(Field(c, "cam_K", camera_path, where), 9, camera_path, where + ".cam_K");
    image.K.fx = K[0];
    image.K.cx = K[2];
    image.K.fy = K[4];
    image.K.cy = K[5];
    image.depth_scale_mm = Field(c, "depth_scale", camera_path, where).get<double>();
    if (c.contains("cam_R_w2c")) {
      image.X_CW = PoseFrom(Numbers(c["cam_R_w2c"], 9, camera_path, where + ".cam_R_w2c"),
                            Numbers(Field(c, "cam_t_w2c", camera_path, where), 3, camera_path,
                                    where + ".cam_t_w2c"));
    }
    if (c.contains("projector_t")) {
      const auto t = Numbers(c["projector_t"], 3, camera_path, where + ".projector_t");
      image.p_CProjector = Eigen::Vector3d(t[0], t[1], t[2]) / 1000.0;
    }
    const fs::path depth_path = root / "depth" / (Id6(image.im_id) + ".png");
    const cv::Mat depth = cv::imread(depth_path.string(), cv::IMREAD_UNCHANGED);
    if (depth.empty() || depth.type() != CV_16UC1) {
      throw GeometryError(depth_path.string(), "cannot read a 16-bit depth PNG");
    }
    image.K.width = c.contains("width") ? c["width"].get<int>() : depth.cols;
    image.K.height = c.contains("height") ? c["height"].get<int>() : depth.rows;
    if (depth.cols != image.K.width || depth.rows != image.K.height) {
      throw GeometryError(depth_path.string(), "size differs from scene_camera.json");
    }
    image.depth = geometry::DepthImage(depth.cols, depth.rows);
    for (int v = 0; v < depth.rows; ++v) {
      for (int u = 0; u < depth.cols; ++u) {
        image.depth.at(u, v) = static_cast<float>(depth.at<std::uint16_t>(v, u) *
                                                  image.depth_scale_mm / 1000.0);
      }
    }
    const Json& gts = Field(gt, it.key().c_str(), gt_path, "scene_gt");
    const Json& infos = Field(info, it.key().c_str(), info_path, "scene_gt_info");
    if (!gts.is_array() || !infos.is_array() || gts.size() != infos.size()) {
      throw GeometryError(info_path.string(), where + ": gt and gt_info lists differ in length");
    }
    for (std::size_t g = 0; g < gts.size(); ++g) {
      const std::string gw = where + " gt " + std::to_string(g);
      BopGt entry;
      entry.obj_id = Field(gts[g], "obj_id", gt_path, gw).get<int>();
      entry.X_CO = PoseFrom(Numbers(Field(gts[g], "cam_R_m2c", gt_path, gw), 9, gt_path, gw),
                            Numbers(Field(gts[g], "cam_t_m2c", gt_path, gw), 3, gt_path, gw));
      image.gt.push_back(entry);
      BopGtInfo gi;
      const auto box = [&](const char* key) {
        const auto v = Numbers(Field(infos[g], key, info_path, gw), 4, info_path, gw + "." + key);
        return std::array<int, 4>{static_cast<int>(v[0]), static_cast<int>(v[1]),
                                  static_cast<int>(v[2]), static_cast<int>(v[3])};
      };
      gi.bbox_obj = box("bbox_obj");
      gi.bbox_visib = box("bbox_visib");
      gi.px_count_all = Field(infos[g], "px_count_all", info_path, gw).get<int>();
      gi.px_count_valid = Field(infos[g], "px_count_valid", info_path, gw).get<int>();
      gi.px_count_visib = Field(infos[g], "px_count_visib", info_path, gw).get<int>();
      gi.visib_fract = Field(infos[g], "visib_fract", info_path, gw).get<double>();
      image.gt_info.push_back(gi);
      const std::string mask_name = Id6(image.im_id) + "_" + Id6(static_cast<int>(g)) + ".png";
      image.masks.push_back(ReadMask(root / "mask" / mask_name, image.K.width, image.K.height));
      image.masks_visib.push_back(
          ReadMask(root / "mask_visib" / mask_name, image.K.width, image.K.height));
    }
    scene.images.push_back(std::move(image));
  }
  return scene;
}

std::vector<int> ListBopScenes(const std::string& dir, const std::string& split) {
  std::vector<int> ids;
  const fs::path root = fs::path(dir) / split;
  std::error_code ec;
  if (!fs::is_directory(root, ec)) throw GeometryError(root.string(), "no such dataset split");
  for (const auto& entry : fs::directory_iterator(root)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_directory() && name.size() == 6 &&
        name.find_first_not_of("0123456789") == std::string::npos) {
      ids.push_back(std::stoi(name));
    }
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

void WriteBopResults(const std::string& path, const std::vector<BopResult>& results) {
  std::ofstream out(path);
  if (!out) throw GeometryError(path, "cannot open file for writing");
  out << "scene_id,im_id,obj_id,score,R,t,time";
  char buffer[64];
  const auto num = [&](double v) {
    std::snprintf(buffer, sizeof(buffer), "%.17g", v);
    return std::string(buffer);
  };
  for (const auto& r : results) {
    out << "\n" << r.scene_id << "," << r.im_id << "," << r.obj_id << "," << num(r.score) << ",";
    for (int i = 0; i < 9; ++i) out << (i ? " " : "") << num(r.X_CO.linear()(i / 3, i % 3));
    out << ",";
    for (int i = 0; i < 3; ++i) out << (i ? " " : "") << num(r.X_CO.translation()[i] * 1000.0);
    out << "," << num(r.time_s);
  }
  out << "\n";
  if (!out) throw GeometryError(path, "write failed");
}

std::vector<BopResult> ReadBopResults(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw GeometryError(path, "cannot open file");
  std::vector<BopResult> results;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (number == 1 && line.find("scene_id,im_id,obj_id,score,R,t,time") != std::string::npos) continue;
    std::vector<std::string> fields;
    std::stringstream ss(line);
    for (std::string f; std::getline(ss, f, ',');) fields.push_back(f);
    const auto bad = [&](const std::string& what) {
      return GeometryError(path, "line " + std::to_string(number) + ": " + what);
    };
    if (fields.size() != 7) throw bad("expected 7 comma-separated fields, got " + std::to_string(fields.size()));
    const auto numbers = [&](const std::string& text, std::size_t n, const char* what) {
      std::vector<double> v;
      std::istringstream s(text);
      for (double x; s >> x;) v.push_back(x);
      if (v.size() != n || !s.eof()) throw bad(std::string(what) + " must be " + std::to_string(n) + " numbers");
      return v;
    };
    BopResult r;
    try {
      r.scene_id = std::stoi(fields[0]);
      r.im_id = std::stoi(fields[1]);
      r.obj_id = std::stoi(fields[2]);
      r.score = std::stod(fields[3]);
      r.time_s = std::stod(fields[6]);
    } catch (const std::exception&) {
      throw bad("scene_id, im_id, obj_id, score and time must be numbers");
    }
    r.X_CO = PoseFrom(numbers(fields[4], 9, "R"), numbers(fields[5], 3, "t"));
    results.push_back(r);
  }
  return results;
}

}  // namespace binpick::datasets
