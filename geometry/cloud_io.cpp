// PCD and PLY point cloud files. Our own readers and writers (so that every bad file gets a
// precise error and round trips are exact); LZF for binary_compressed PCD comes from PCL.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include <pcl/io/lzf.h>

#include "binpick/geometry/errors.h"
#include "binpick/geometry/point_cloud.h"

namespace binpick::geometry {
namespace {

std::string ReadWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw GeometryError(path, "cannot open file");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

std::vector<std::string> Split(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> tokens;
  for (std::string t; in >> t;) tokens.push_back(t);
  return tokens;
}

long ParseCount(const std::string& path, const std::string& what, const std::string& text) {
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (end == text.c_str() || *end != '\0' || v < 0) {
    throw GeometryError(path, "header: " + what + " must be a non-negative integer, got \"" +
                                  text + "\"");
  }
  return v;
}

// A PCD header's VIEWPOINT: tx ty tz qw qx qy qz.
Eigen::Isometry3d ParseViewpoint(const std::string& path, const std::vector<std::string>& values) {
  if (values.size() != 7) {
    throw GeometryError(path, "header: VIEWPOINT needs 7 numbers (tx ty tz qw qx qy qz), got " + std::to_string(values.size()));
  }
  double v[7];
  for (int k = 0; k < 7; ++k) {
    char* end = nullptr;
    v[k] = std::strtod(values[static_cast<std::size_t>(k)].c_str(), &end);
    if (end == values[static_cast<std::size_t>(k)].c_str() || *end != '\0' || !std::isfinite(v[k])) {
      throw GeometryError(path, "header: VIEWPOINT value " + std::to_string(k + 1) + " is not a finite number: \"" +
                                    values[static_cast<std::size_t>(k)] + "\"");
    }
  }
  const Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
  if (!(q.norm() > 1e-9)) throw GeometryError(path, "header: VIEWPOINT quaternion is zero");
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q.normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  return X;
}

// X as a PCD VIEWPOINT.
std::string ViewpointText(const Eigen::Isometry3d& X) {
  const Eigen::Quaterniond q(X.linear());
  std::ostringstream out;
  out.precision(17);
  out << X.translation().x() << " " << X.translation().y() << " " << X.translation().z() << " " << q.w() << " " << q.x()
      << " " << q.y() << " " << q.z();
  return out.str();
}

// One scalar column: where it is and how it is stored.
struct Column {
  std::string name;
  char type = 'F';  // F float, I signed, U unsigned.
  int size = 4;     // bytes
  int count = 1;
};

double ReadScalar(const char* p, char type, int size, bool swap = false) {
  unsigned char bytes[8];
  std::memcpy(bytes, p, static_cast<std::size_t>(size));
  if (swap) std::reverse(bytes, bytes + size);
  switch (type) {
    case 'F':
      if (size == 4) {
        float f;
        std::memcpy(&f, bytes, 4);
        return f;
      } else {
        double d;
        std::memcpy(&d, bytes, 8);
        return d;
      }
    case 'I':
      switch (size) {
        case 1: { std::int8_t v; std::memcpy(&v, bytes, 1); return v; }
        case 2: { std::int16_t v; std::memcpy(&v, bytes, 2); return v; }
        case 4: { std::int32_t v; std::memcpy(&v, bytes, 4); return v; }
        default: { std::int64_t v; std::memcpy(&v, bytes, 8); return static_cast<double>(v); }
      }
    default:
      switch (size) {
        case 1: { std::uint8_t v; std::memcpy(&v, bytes, 1); return v; }
        case 2: { std::uint16_t v; std::memcpy(&v, bytes, 2); return v; }
        case 4: { std::uint32_t v; std::memcpy(&v, bytes, 4); return v; }
        default: { std::uint64_t v; std::memcpy(&v, bytes, 8); return static_cast<double>(v); }
      }
  }
}

// Fills the cloud from a point-major table of values: value(point, column).
template <class ValueAt>
PointCloud Assemble(const std::string& path, const std::vector<Column>& columns, std::size_t n,
                    int width, int height, NanPolicy nan, const char* nx, const char* ny,
                    const char* nz, ValueAt value) {
  std::map<std::string, std::size_t> index;
  for (std::size_t c = 0; c < columns.size(); ++c) index.emplace(columns[c].name, c);
  for (const char* axis : {"x", "y", "z"}) {
    if (!index.count(axis)) throw GeometryError(path, std::string("no field \"") + axis + "\"");
  }
  // Normals under the format's usual names, else under the other format's (PCL writes PLY
  // normals as normal_x/y/z).
  const bool usual = index.count(nx) && index.count(ny) && index.count(nz);
  const bool pcl_names = index.count("normal_x") && index.count("normal_y") && index.count("normal_z");
  const bool short_names = index.count("nx") && index.count("ny") && index.count("nz");
  if (!usual && pcl_names) {
    nx = "normal_x", ny = "normal_y", nz = "normal_z";
  } else if (!usual && short_names) {
    nx = "nx", ny = "ny", nz = "nz";
  }
  const bool normals = usual || pcl_names || short_names;
  const bool labels = index.count("label") > 0;
  if (n == 0) throw GeometryError(path, "cloud has no points");
  const bool organised = height > 1;
  const bool keep_nan = nan == NanPolicy::kKeep || (nan == NanPolicy::kDefault && organised);
  PointCloud cloud;
  cloud.points.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f p(static_cast<float>(value(i, index["x"])),
                            static_cast<float>(value(i, index["y"])),
                            static_cast<float>(value(i, index["z"])));
    if (std::isinf(p.x()) || std::isinf(p.y()) || std::isinf(p.z())) {
      throw GeometryError(path, "point " + std::to_string(i) + " has an infinite coordinate");
    }
    if (p.hasNaN()) {
      if (nan == NanPolicy::kDrop) continue;
      if (!keep_nan) {
        throw GeometryError(path, "point " + std::to_string(i) +
                                      " has a NaN coordinate (an unorganised cloud must be "
                                      "dense; read with NanPolicy::kDrop to skip such points)");
      }
    }
    cloud.points.push_back(p);
    if (normals) {
      cloud.normals.emplace_back(static_cast<float>(value(i, index[nx])),
                                 static_cast<float>(value(i, index[ny])),
                                 static_cast<float>(value(i, index[nz])));
    }
    if (labels) cloud.labels.push_back(static_cast<std::int32_t>(value(i, index["label"])));
  }
  if (cloud.points.empty()) throw GeometryError(path, "cloud has no valid points");
  if (cloud.points.size() == n && organised) {
    cloud.width = width;
    cloud.height = height;
  } else {
    cloud.width = static_cast<int>(cloud.points.size());
    cloud.height = 1;
  }
  return cloud;
}

// ------------------------------------------------------------------------------------------
// PCD
// ------------------------------------------------------------------------------------------

// `viewpoint` receives the header's VIEWPOINT (identity without one).
PointCloud ParsePcd(const std::string& path, const std::string& data, NanPolicy nan, Eigen::Isometry3d& viewpoint) {
  std::vector<Column> columns;
  std::vector<std::string> fields, sizes, types, counts;
  long width = -1, height = -1, points = -1;
  viewpoint = Eigen::Isometry3d::Identity();
  std::string format;
  std::size_t pos = 0;
  while (format.empty()) {
    if (pos >= data.size()) throw GeometryError(path, "header: no DATA line (not a PCD file?)");
    const std::size_t eol = data.find('\n', pos);
    if (eol == std::string::npos) throw GeometryError(path, "header: truncated");
    std::string line = data.substr(pos, eol - pos);
    pos = eol + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto tokens = Split(line);
    if (tokens.empty() || tokens[0][0] == '#') continue;
    const std::string& key = tokens[0];
    const std::vector<std::string> rest(tokens.begin() + 1, tokens.end());
    if (key == "VERSION") {
    } else if (key == "VIEWPOINT") {
      viewpoint = ParseViewpoint(path, rest);
    } else if (key == "FIELDS" || key == "COLUMNS") {
      fields = rest;
    } else if (key == "SIZE") {
      sizes = rest;
    } else if (key == "TYPE") {
      types = rest;
    } else if (key == "COUNT") {
      counts = rest;
    } else if (key == "WIDTH" && rest.size() == 1) {
      width = ParseCount(path, "WIDTH", rest[0]);
    } else if (key == "HEIGHT" && rest.size() == 1) {
      height = ParseCount(path, "HEIGHT", rest[0]);
    } else if (key == "POINTS" && rest.size() == 1) {
      points = ParseCount(path, "POINTS", rest[0]);
    } else if (key == "DATA" && rest.size() == 1) {
      format = rest[0];
    } else {
      throw GeometryError(path, "header: unexpected line \"" + line + "\"");
    }
  }
  if (fields.empty()) throw GeometryError(path, "header: no FIELDS line");
  if (sizes.size() != fields.size() || types.size() != fields.size()) {
    throw GeometryError(path, "header: FIELDS has " + std::to_string(fields.size()) +
                                  " names but SIZE has " + std::to_string(sizes.size()) +
                                  " and TYPE " + std::to_string(types.size()));
  }
  if (!counts.empty() && counts.size() != fields.size()) {
    throw GeometryError(path, "header: COUNT has " + std::to_string(counts.size()) +
                                  " entries for " + std::to_string(fields.size()) + " fields");
  }
  if (width < 0) throw GeometryError(path, "header: no WIDTH line");
  if (height < 0) height = 1;
  if (points < 0) points = width * height;
  if (points != width * height) {
    throw GeometryError(path, "header: POINTS " + std::to_string(points) + " != WIDTH " +
                                  std::to_string(width) + " x HEIGHT " + std::to_string(height));
  }
  std::size_t record = 0;
  std::vector<std::size_t> offsets;
  for (std::size_t f = 0; f < fields.size(); ++f) {
    Column c;
    c.name = fields[f];
    c.size = static_cast<int>(ParseCount(path, "SIZE", sizes[f]));
    c.type = types[f].size() == 1 ? types[f][0] : '?';
    c.count = counts.empty() ? 1 : static_cast<int>(ParseCount(path, "COUNT", counts[f]));
    const bool size_ok = c.type == 'F' ? (c.size == 4 || c.size == 8)
                                       : (c.size == 1 || c.size == 2 || c.size == 4 || c.size == 8);
    if ((c.type != 'F' && c.type != 'I' && c.type != 'U') || !size_ok) {
      throw GeometryError(path, "header: field \"" + c.name + "\" has unsupported TYPE " +
                                    types[f] + " SIZE " + sizes[f]);
    }
    offsets.push_back(record);
    record += static_cast<std::size_t>(c.size) * c.count;
    columns.push_back(c);
  }
  const std::size_t n = static_cast<std::size_t>(points);
  if (format == "ascii") {
    std::vector<double> values;
    std::size_t per_point = 0;
    std::vector<std::size_t> first;  // First token of each field within a point.
    for (const auto& c : columns) {
      first.push_back(per_point);
      per_point += c.count;
    }
    values.reserve(n * per_point);
    const char* p = data.c_str() + pos;
    const char* end = data.c_str() + data.size();
    while (p < end && values.size() < n * per_point) {
      while (p < end && std::isspace(static_cast<unsigned char>(*p))) ++p;
      if (p >= end) break;
      char* next = nullptr;
      const double v = std::strtod(p, &next);
      if (next == p) {
        const std::size_t point = values.size() / per_point;
        throw GeometryError(path, "point " + std::to_string(point) + ": not a number: \"" +
                                      std::string(p, std::min<std::size_t>(12, end - p)) + "\"");
      }
      values.push_back(v);
      p = next;
    }
    if (values.size() < n * per_point) {
      throw GeometryError(path, "truncated: header says " + std::to_string(n) +
                                    " points, data holds " + std::to_string(values.size() / per_point));
    }
    return Assemble(path, columns, n, static_cast<int>(width), static_cast<int>(height), nan,
                    "normal_x", "normal_y", "normal_z",
                    [&](std::size_t i, std::size_t c) { return values[i * per_point + first[c]]; });
  }
  if (format == "binary") {
    const std::size_t available = data.size() - pos;
    if (available < n * record) {
      throw GeometryError(path, "truncated: expected " + std::to_string(n * record) +
                                    " bytes of point data, found " + std::to_string(available));
    }
    const char* base = data.data() + pos;
    return Assemble(path, columns, n, static_cast<int>(width), static_cast<int>(height), nan,
                    "normal_x", "normal_y", "normal_z", [&](std::size_t i, std::size_t c) {
                      return ReadScalar(base + i * record + offsets[c], columns[c].type,
                                        columns[c].size);
                    });
  }
  if (format == "binary_compressed") {
    if (data.size() - pos < 8) throw GeometryError(path, "truncated: no compressed block sizes");
    std::uint32_t compressed = 0, uncompressed = 0;
    std::memcpy(&compressed, data.data() + pos, 4);
    std::memcpy(&uncompressed, data.data() + pos + 4, 4);
    if (data.size() - pos - 8 < compressed) {
      throw GeometryError(path, "truncated: compressed block of " + std::to_string(compressed) +
                                    " bytes, file holds " + std::to_string(data.size() - pos - 8));
    }
    if (uncompressed != n * record) {
      throw GeometryError(path, "compressed block unpacks to " + std::to_string(uncompressed) +
                                    " bytes, the header needs " + std::to_string(n * record));
    }
    std::vector<char> raw(uncompressed);
    const unsigned got = pcl::lzfDecompress(data.data() + pos + 8, compressed, raw.data(),
                                            static_cast<unsigned>(raw.size()));
    if (got != uncompressed) throw GeometryError(path, "corrupt compressed point data");
    // Field-major: all points' values of field 0, then field 1, ...
    std::vector<std::size_t> field_start;
    std::size_t at = 0;
    for (const auto& c : columns) {
      field_start.push_back(at);
      at += n * static_cast<std::size_t>(c.size) * c.count;
    }
    return Assemble(path, columns, n, static_cast<int>(width), static_cast<int>(height), nan,
                    "normal_x", "normal_y", "normal_z", [&](std::size_t i, std::size_t c) {
                      const std::size_t stride = static_cast<std::size_t>(columns[c].size) * columns[c].count;
                      return ReadScalar(raw.data() + field_start[c] + i * stride, columns[c].type,
                                        columns[c].size);
                    });
  }
  throw GeometryError(path, "header: unknown DATA format \"" + format +
                                "\" (expected ascii, binary or binary_compressed)");
}

// ------------------------------------------------------------------------------------------
// PLY
// ------------------------------------------------------------------------------------------

struct PlyProperty {
  std::string name;
  char type = 'F';
  int size = 4;
  bool list = false;
  char count_type = 'U';
  int count_size = 1;
};

struct PlyElement {
  std::string name;
  std::size_t count = 0;
  std::vector<PlyProperty> properties;
};

bool PlyType(const std::string& t, char& type, int& size) {
  static const std::map<std::string, std::pair<char, int>> types = {
      {"char", {'I', 1}},   {"int8", {'I', 1}},    {"uchar", {'U', 1}},   {"uint8", {'U', 1}},
      {"short", {'I', 2}},  {"int16", {'I', 2}},   {"ushort", {'U', 2}},  {"uint16", {'U', 2}},
      {"int", {'I', 4}},    {"int32", {'I', 4}},   {"uint", {'U', 4}},    {"uint32", {'U', 4}},
      {"float", {'F', 4}},  {"float32", {'F', 4}}, {"double", {'F', 8}},  {"float64", {'F', 8}}};
  const auto it = types.find(t);
  if (it == types.end()) return false;
  type = it->second.first;
  size = it->second.second;
  return true;
}

PointCloud ParsePly(const std::string& path, const std::string& data, NanPolicy nan) {
  std::istringstream header(data);
  std::string line;
  if (!std::getline(header, line) || line.rfind("ply", 0) != 0) {
    throw GeometryError(path, "header: first line is not \"ply\"");
  }
  std::string format;
  std::vector<PlyElement> elements;
  bool ended = false;
  while (std::getline(header, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto t = Split(line);
    if (t.empty() || t[0] == "comment" || t[0] == "obj_info") continue;
    if (t[0] == "end_header") {
      ended = true;
      break;
    }
    if (t[0] == "format" && t.size() >= 2) {
      format = t[1];
    } else if (t[0] == "element" && t.size() == 3) {
      elements.push_back({t[1], static_cast<std::size_t>(ParseCount(path, "element count", t[2])), {}});
    } else if (t[0] == "property" && !elements.empty()) {
      PlyProperty p;
      bool ok = false;
      if (t.size() == 5 && t[1] == "list") {
        p.list = true;
        p.name = t[4];
        ok = PlyType(t[2], p.count_type, p.count_size) && PlyType(t[3], p.type, p.size);
      } else if (t.size() == 3) {
        p.name = t[2];
        ok = PlyType(t[1], p.type, p.size);
      }
      if (!ok) throw GeometryError(path, "header: bad property line \"" + line + "\"");
      elements.back().properties.push_back(p);
    } else {
      throw GeometryError(path, "header: unexpected line \"" + line + "\"");
    }
  }
  if (!ended) throw GeometryError(path, "header: no end_header line");
  if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian") {
    throw GeometryError(path, "header: unknown format \"" + format + "\"");
  }
  const auto vertex_it = std::find_if(elements.begin(), elements.end(),
                                      [](const PlyElement& e) { return e.name == "vertex"; });
  if (vertex_it == elements.end()) throw GeometryError(path, "no vertex element");
  const std::size_t n = vertex_it->count;
  std::vector<Column> columns;
  for (const auto& p : vertex_it->properties) {
    if (!p.list) columns.push_back({p.name, p.type, p.size, 1});
  }
  std::vector<double> values;  // Point-major, one per non-list vertex property.
  values.reserve(n * columns.size());
  const std::size_t body = static_cast<std::size_t>(header.tellg());
  const bool swap = format == "binary_big_endian";
  const char* p = data.data() + body;
  const char* end = data.data() + data.size();
  const auto truncated = [&](const PlyElement& e, std::size_t i) {
    return GeometryError(path, "truncated: element " + e.name + " " + std::to_string(i) +
                                   " of " + std::to_string(e.count) + " is missing");
  };
  for (const auto& element : elements) {
    const bool is_vertex = &element == &*vertex_it;
    for (std::size_t i = 0; i < element.count; ++i) {
      for (const auto& prop : element.properties) {
        if (format == "ascii") {
          const auto next_number = [&]() {
            while (p < end && std::isspace(static_cast<unsigned char>(*p))) ++p;
            char* stop = nullptr;
            const double v = std::strtod(p, &stop);
            if (stop == p) throw truncated(element, i);
            p = stop;
            return v;
          };
          if (prop.list) {
            const auto k = static_cast<long>(next_number());
            for (long j = 0; j < k; ++j) next_number();
          } else {
            const double v = next_number();
            if (is_vertex) values.push_back(v);
          }
        } else if (prop.list) {
          if (end - p < prop.count_size) throw truncated(element, i);
          const auto k = static_cast<long>(ReadScalar(p, prop.count_type, prop.count_size, swap));
          p += prop.count_size;
          if (end - p < k * prop.size) throw truncated(element, i);
          p += k * prop.size;
        } else {
          if (end - p < prop.size) throw truncated(element, i);
          const double v = ReadScalar(p, prop.type, prop.size, swap);
          p += prop.size;
          if (is_vertex) values.push_back(v);
        }
      }
    }
  }
  const std::size_t per_point = columns.size();
  return Assemble(path, columns, n, static_cast<int>(n), 1, nan, "nx", "ny", "nz",
                  [&](std::size_t i, std::size_t c) { return values[i * per_point + c]; });
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  std::string tail = s.substr(s.size() - suffix.size());
  std::transform(tail.begin(), tail.end(), tail.begin(), ::tolower);
  return tail == suffix;
}

void Require(std::ofstream& out, const std::string& path) {
  if (!out) throw GeometryError(path, "write failed");
}

template <class T>
void Append(std::string& buffer, T value) {
  const char* bytes = reinterpret_cast<const char*>(&value);
  buffer.append(bytes, sizeof(T));
}

// One record per point, x y z [nx ny nz] [label]: the point-major layout that PCD ascii and
// binary and PLY share.
void WriteAsciiRecords(std::ofstream& out, const PointCloud& cloud) {
  out.precision(std::numeric_limits<float>::max_digits10);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud.points[i];
    out << p.x() << " " << p.y() << " " << p.z();
    if (cloud.has_normals()) {
      out << " " << cloud.normals[i].x() << " " << cloud.normals[i].y() << " "
          << cloud.normals[i].z();
    }
    if (cloud.has_labels()) out << " " << cloud.labels[i];
    out << "\n";
  }
}

void AppendBinaryRecords(std::string& buffer, const PointCloud& cloud) {
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    for (int k = 0; k < 3; ++k) Append(buffer, cloud.points[i][k]);
    if (cloud.has_normals()) {
      for (int k = 0; k < 3; ++k) Append(buffer, cloud.normals[i][k]);
    }
    if (cloud.has_labels()) Append(buffer, cloud.labels[i]);
  }
}

}  // namespace

PointCloud ReadPcd(const std::string& path, NanPolicy nan) {
  Eigen::Isometry3d viewpoint;
  PointCloud cloud = ParsePcd(path, ReadWholeFile(path), nan, viewpoint);
  cloud.X_CS = viewpoint;
  return cloud;
}

PointCloud ReadPly(const std::string& path, NanPolicy nan) {
  return ParsePly(path, ReadWholeFile(path), nan);
}

PointCloud ReadCloud(const std::string& path, NanPolicy nan) {
  if (EndsWith(path, ".pcd")) return ReadPcd(path, nan);
  if (EndsWith(path, ".ply")) return ReadPly(path, nan);
  throw GeometryError(path, "unknown cloud file type (expected .pcd or .ply)");
}

void WritePcd(const std::string& path, const PointCloud& cloud, PcdFormat format) {
  cloud.CheckConsistent();
  std::ofstream out(path, std::ios::binary);
  if (!out) throw GeometryError(path, "cannot open file for writing");
  const std::size_t n = cloud.size();
  std::string fields = "x y z", sizes = "4 4 4", types = "F F F", counts = "1 1 1";
  if (cloud.has_normals()) {
    fields += " normal_x normal_y normal_z";
    sizes += " 4 4 4";
    types += " F F F";
    counts += " 1 1 1";
  }
  if (cloud.has_labels()) {
    fields += " label";
    sizes += " 4";
    types += " I";
    counts += " 1";
  }
  const char* data = format == PcdFormat::kAscii    ? "ascii"
                     : format == PcdFormat::kBinary ? "binary"
                                                    : "binary_compressed";
  out << "# .PCD v0.7 - Point Cloud Data file format (written by binpick)\nVERSION 0.7\n"
      << "FIELDS " << fields << "\nSIZE " << sizes << "\nTYPE " << types << "\nCOUNT " << counts
      << "\nWIDTH " << cloud.width << "\nHEIGHT " << cloud.height
      << "\nVIEWPOINT " << ViewpointText(cloud.X_CS) << "\nPOINTS " << n << "\nDATA " << data << "\n";
  if (format == PcdFormat::kAscii) {
    WriteAsciiRecords(out, cloud);
  } else {
    std::string buffer;
    if (format == PcdFormat::kBinary) {
      AppendBinaryRecords(buffer, cloud);
      out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    } else {
      for (int k = 0; k < 3; ++k) {
        for (std::size_t i = 0; i < n; ++i) Append(buffer, cloud.points[i][k]);
      }
      if (cloud.has_normals()) {
        for (int k = 0; k < 3; ++k) {
          for (std::size_t i = 0; i < n; ++i) Append(buffer, cloud.normals[i][k]);
        }
      }
      if (cloud.has_labels()) {
        for (std::size_t i = 0; i < n; ++i) Append(buffer, cloud.labels[i]);
      }
      // LZF may expand incompressible data slightly; leave room.
      std::vector<char> packed(buffer.size() + buffer.size() / 16 + 64);
      const unsigned size = pcl::lzfCompress(buffer.data(), static_cast<unsigned>(buffer.size()),
                                             packed.data(), static_cast<unsigned>(packed.size()));
      if (size == 0 && !buffer.empty()) throw GeometryError(path, "compression failed");
      const std::uint32_t sizes_out[2] = {size, static_cast<std::uint32_t>(buffer.size())};
      out.write(reinterpret_cast<const char*>(sizes_out), 8);
      out.write(packed.data(), size);
    }
  }
  Require(out, path);
}

void WritePly(const std::string& path, const PointCloud& cloud, PlyFormat format) {
  cloud.CheckConsistent();
  std::ofstream out(path, std::ios::binary);
  if (!out) throw GeometryError(path, "cannot open file for writing");
  out << "ply\nformat " << (format == PlyFormat::kAscii ? "ascii" : "binary_little_endian")
      << " 1.0\ncomment written by binpick\nelement vertex " << cloud.size()
      << "\nproperty float x\nproperty float y\nproperty float z\n";
  if (cloud.has_normals()) out << "property float nx\nproperty float ny\nproperty float nz\n";
  if (cloud.has_labels()) out << "property int label\n";
  out << "end_header\n";
  if (format == PlyFormat::kAscii) {
    WriteAsciiRecords(out, cloud);
  } else {
    std::string buffer;
    AppendBinaryRecords(buffer, cloud);
    out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
  }
  Require(out, path);
}

}  // namespace binpick::geometry
