// `binpick parts`: the part zoo's procedural meshes (datasets/part_zoo.h).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include <nlohmann/json.hpp>

#include "binpick/datasets/part_zoo.h"
#include "binpick/geometry/iso_surface.h"
#include "tools/commands.h"
#include "tools/progress.h"
#include "tools/verbosity.h"

namespace binpick::tools {
namespace {

struct MakeArgs {
  std::string family;
  std::string variant;
  std::vector<std::string> set;
  std::string out;
};

struct ZooArgs {
  std::string out;
  std::string which = "all";
};

// "key=value" pairs, values in mm.
std::map<std::string, double> ParseSettings(const std::vector<std::string>& set) {
  std::map<std::string, double> out;
  for (const std::string& s : set) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0) throw spec::SpecError("--set", "expected key=value, got \"" + s + "\"");
    try {
      std::size_t used = 0;
      const double v = std::stod(s.substr(eq + 1), &used);
      if (used != s.size() - eq - 1) throw std::invalid_argument("trailing text");
      out[s.substr(0, eq)] = v;
    } catch (const std::exception&) {
      throw spec::SpecError("--set " + s.substr(0, eq), "not a number: \"" + s.substr(eq + 1) + "\"");
    }
  }
  return out;
}

void Write(const std::string& path, const geometry::TriangleMesh& mesh) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".stl") geometry::WriteStlMesh(path, mesh, 1000.0);
  else if (ext == ".ply") geometry::WritePlyMesh(path, mesh, 1000.0);
  else throw spec::SpecError("--out", "must end in .stl or .ply, got \"" + path + "\"");
}

std::string Describe(const geometry::TriangleMesh& mesh) {
  const Eigen::Vector3d size = mesh.BoundingBox().sizes() * 1000.0;
  char line[160];
  std::snprintf(line, sizeof(line), "%.1f x %.1f x %.1f mm, %zu triangles, %.1f cm^3", size.x(), size.y(), size.z(),
                mesh.triangles.size(), geometry::SignedVolume(mesh) * 1e6);
  return line;
}

int RunList() {
  std::printf("families (parameters in mm, with their defaults):\n");
  for (const std::string& f : datasets::PartFamilies()) {
    std::string params;
    for (const auto& [k, v] : datasets::FamilyDefaults(f)) {
      char one[64];
      std::snprintf(one, sizeof(one), "%s%s=%g", params.empty() ? "" : " ", k.c_str(), v);
      params += one;
    }
    const auto variants = datasets::FamilyVariants(f);
    std::string vs;
    for (const auto& v : variants) vs += (vs.empty() ? "" : "|") + v;
    std::printf("  %-8s %s%s\n", f.c_str(), vs.empty() ? "" : ("--variant " + vs + "  ").c_str(), params.c_str());
  }
  std::printf("zoo (development set, then test set; the T-LESS parts in data/parts/tless are development parts too):\n");
  for (const bool test : {false, true}) {
    for (const auto& z : datasets::PartZoo()) {
      if (z.test != test) continue;
      std::printf("  %-5s %-18s %-8s %-2s %s\n", test ? "test" : "dev", z.name.c_str(), z.spec.family.c_str(), z.spec.variant.c_str(), z.kind.c_str());
    }
  }
  return kExitOk;
}

int RunMake(const MakeArgs& args) {
  return ReportingErrors("binpick parts make", [&] {
    datasets::PartSpec spec{args.family, args.variant, ParseSettings(args.set)};
    const geometry::TriangleMesh mesh = datasets::MakePart(spec);
    Write(args.out, mesh);
    std::printf("wrote %s: %s %s, %s\n", args.out.c_str(), args.family.c_str(), args.variant.c_str(), Describe(mesh).c_str());
    return kExitOk;
  });
}

int RunZoo(const ZooArgs& args) {
  return ReportingErrors("binpick parts zoo", [&] {
    std::error_code ec;
    std::filesystem::create_directories(args.out, ec);
    if (ec) throw geometry::GeometryError(args.out, "cannot create the directory: " + ec.message());
    std::vector<const datasets::ZooPart*> parts;
    for (const auto& z : datasets::PartZoo()) {
      if (args.which == "all" || (args.which == "test") == z.test) parts.push_back(&z);
    }
    ProgressBar bar("parts");
    nlohmann::ordered_json index = nlohmann::ordered_json::array();
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const datasets::ZooPart& z = *parts[i];
      const auto t0 = std::chrono::steady_clock::now();
      const geometry::TriangleMesh mesh = datasets::MakePart(z.spec);
      const std::string file = z.name + ".stl";
      Write((std::filesystem::path(args.out) / file).string(), mesh);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (Verbose()) std::fprintf(stderr, "%s: %s, %.1f s\n", z.name.c_str(), Describe(mesh).c_str(), s);
      nlohmann::ordered_json params = nlohmann::ordered_json::object();
      for (const auto& [k, v] : datasets::FamilyDefaults(z.spec.family)) params[k] = z.spec.params.count(k) ? z.spec.params.at(k) : v;
      const Eigen::Vector3d size = mesh.BoundingBox().sizes() * 1000.0;
      index.push_back({{"name", z.name}, {"file", file}, {"unit", "mm"}, {"set", z.test ? "test" : "dev"}, {"family", z.spec.family},
                       {"variant", z.spec.variant}, {"kind", z.kind}, {"params_mm", params},
                       {"size_mm", {size.x(), size.y(), size.z()}}, {"triangles", mesh.triangles.size()}});
      bar.Update(static_cast<int>(i + 1), static_cast<int>(parts.size()));
    }
    const std::string path = (std::filesystem::path(args.out) / "zoo.json").string();
    std::ofstream out(path);
    out << index.dump(2) << "\n";
    if (!out) throw geometry::GeometryError(path, "write failed");
    std::printf("wrote %zu parts (%s) to %s, listed in zoo.json\n", parts.size(), args.which.c_str(), args.out.c_str());
    return kExitOk;
  });
}

}  // namespace

void AddPartsCommand(CLI::App& app) {
  CLI::App* parts = AddCommandGroup(app, "parts",
                                    "The part zoo: procedural, watertight meshes of the shapes bin picking meets (brackets, plates, "
                                    "shafts, washers, tubes, elbows, nuts, bolts, profiles, gears, cast blocks), for trying work "
                                    "detection on parts beyond the shipped ones.");
  parts->add_subcommand("list", "Print the families with their parameters and defaults, and the zoo's parts with their set.")
      ->callback([] { (void)RunList(); });
  auto make = std::make_shared<MakeArgs>();
  CLI::App* m = parts->add_subcommand(
      "make",
      "Make one part of a family and write its mesh (STL or PLY, millimetres, centred on its bounding box).\n"
      "Example: binpick parts make --family bracket --variant Z --set a=50 --set thickness=2.5 --out /tmp/z.stl");
  m->add_option("--family", make->family, "the family (see `binpick parts list`)")->required();
  m->add_option("--variant", make->variant, "bracket: L, U, Z; profile: T, L, U, H (default the first)");
  m->add_option("--set", make->set, "a parameter, key=value in mm (repeatable); the others keep their defaults");
  m->add_option("--out", make->out, "mesh file to write, .stl or .ply")->required();
  m->callback([make] {
    const int code = RunMake(*make);
    if (code != kExitOk) throw CLI::RuntimeError(code);
  });
  auto zoo = std::make_shared<ZooArgs>();
  CLI::App* z = parts->add_subcommand(
      "zoo",
      "Write every part of the zoo (or one set) as DIR/<name>.stl (mm) and DIR/zoo.json (name, set, family, parameters, size).\n"
      "Example: binpick parts zoo --set test --out /tmp/zoo");
  z->add_option("--out", zoo->out, "directory to write")->required();
  z->add_option("--set", zoo->which, "dev, test or all (default all)")->check(CLI::IsMember({"dev", "test", "all"}));
  z->callback([zoo] {
    const int code = RunZoo(*zoo);
    if (code != kExitOk) throw CLI::RuntimeError(code);
  });
}

}  // namespace binpick::tools
