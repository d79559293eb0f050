// A program of one's own built against an installed binpick: it reads a cell file the way the
// manipulation module does (its grippers, its robot cell and its work types, with each type's
// mesh and symmetries), and checks a work command list against the spec.
//   consumer CELL_FILE WORK_COMMANDS_JSON
#include <cstdio>
#include <exception>
#include <fstream>
#include <sstream>
#include <string>

#include <binpick/cell/cell_file.h>
#include <binpick/module/spec/json.h>
#include <binpick/module/spec/types.h>
#include <binpick/subsystems/work_types.h>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: consumer CELL_FILE WORK_COMMANDS_JSON\n");
    return 1;
  }
  try {
    const binpick::cell::CellFile cell = binpick::cell::CellFile::Read(argv[1]);
    for (const auto& g : cell.grippers()) std::printf("gripper %s\n", g.name.c_str());
    std::printf("robot gripper %s, home of %ld joints\n", cell.planning_cell().gripper.name.c_str(),
                static_cast<long>(cell.planning_cell().home.size()));
    for (const auto& entry : cell.work_types()) {
      const binpick::subsystems::WorkType type = binpick::subsystems::MakeWorkType(entry);
      std::printf("work type %llu: %zu triangles, diameter %.1f mm, %zu discrete symmetries\n",
                  static_cast<unsigned long long>(type.id), type.mesh.triangles.size(), 1000 * type.mesh.Diameter(),
                  type.symmetries.discrete.size());
    }
    std::ifstream in(argv[2]);
    std::stringstream text;
    text << in.rdbuf();
    const auto list = binpick::spec::FromJsonText<binpick::spec::WorkCommandList>(text.str());
    std::printf("work command list: %zu commands, valid\n", list.commands.size());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
  return 0;
}
