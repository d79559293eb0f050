// `binpick docs`: print the generated parts of docs/ from the code's own tables.
#include <iostream>
#include <memory>

#include "binpick/module/core/state_machine.h"
#include "binpick/module/spec/mapping.h"
#include "tools/commands.h"

namespace binpick::tools {

void AddDocsCommand(CLI::App& app) {
  auto which = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand(
      "docs",
      "Print a generated documentation table (Markdown) from the tables in the code:\n"
      "  spec-mapping   spec names, C++ names, JSON keys, M/O, multiplicity; crsIds; subsystem ids\n"
      "  state-machine  the transition table and its Mermaid diagram\n"
      "docs/spec-mapping.md and docs/state-machine.md hold the same text (a test checks).");
  cmd->add_option("WHICH", *which, "spec-mapping or state-machine")
      ->required()
      ->check(CLI::IsMember({"spec-mapping", "state-machine"}));
  cmd->callback([which] {
    std::cout << (*which == "spec-mapping" ? spec::SpecMappingMarkdown()
                                           : module::StateMachineMarkdown());
  });
}

}  // namespace binpick::tools
