// `binpick validate`: read a spec document, check it, print it back normalised.
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <sstream>

#include "binpick/module/spec/error.h"
#include "binpick/module/spec/json.h"
#include "tools/commands.h"

namespace binpick::tools {
namespace {

struct ValidateOptions {
  std::string file;
  std::string type = "work_command_list";
  bool list_types = false;
  bool quiet = false;
};

int RunValidate(const ValidateOptions& options) {
  if (options.list_types) {
    for (const auto& name : spec::SpecTypeNames()) std::cout << name << "\n";
    return kExitOk;
  }
  if (options.file.empty()) {
    std::cerr << "binpick validate: no FILE given (use - for standard input)\n";
    return kExitBadInput;
  }
  std::string text;
  if (options.file == "-") {
    text.assign(std::istreambuf_iterator<char>(std::cin), std::istreambuf_iterator<char>());
  } else {
    std::ifstream in(options.file, std::ios::binary);
    if (!in) {
      std::cerr << "binpick validate: " << options.file << ": cannot open file\n";
      return kExitIoError;
    }
    std::ostringstream buffer;
    buffer << in.rdbuf();
    text = buffer.str();
  }
  try {
    const std::string normalised = spec::NormalizeJsonText(options.type, text);
    if (!options.quiet) std::cout << normalised;
    return kExitOk;
  } catch (const spec::SpecError& e) {
    const std::string source = options.file == "-" ? "standard input" : options.file;
    std::cerr << "binpick validate: " << source << " is not a valid " << options.type << ":\n";
    for (const auto& issue : e.issues()) std::cerr << "  " << issue.ToString() << "\n";
    return kExitBadInput;
  }
}

}  // namespace

void AddValidateCommand(CLI::App& app) {
  auto options = std::make_shared<ValidateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "validate",
      "Read a spec document (JSON), validate it and print it back normalised.\n"
      "On bad input exits 1 and names every bad field with its value, e.g.\n"
      "  commands[0].pick_count: must be at least 1, got 0");
  cmd->add_option("FILE", options->file, "JSON file to check, or - for standard input");
  cmd->add_option("--type", options->type,
                  "spec type of the document (see --list-types); default work_command_list");
  cmd->add_flag("--list-types", options->list_types, "print the type names --type accepts");
  cmd->add_flag("-q,--quiet", options->quiet, "print nothing on success (exit code only)");
  cmd->callback([options] {
    const int code = RunValidate(*options);
    if (code != kExitOk) throw CLI::RuntimeError(code);
  });
}

}  // namespace binpick::tools
