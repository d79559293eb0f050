# The `binpick` command line: the composition root that wires concrete subsystems together.
# Its own headers ("tools/...") by their path from the repository root; the packages' as "binpick/...".
include_directories(${PROJECT_SOURCE_DIR})
find_package(CLI11 REQUIRED)
add_executable(binpick binpick.cpp validate_command.cpp detect_command.cpp dataset_command.cpp dataset_eval.cpp grasp_command.cpp docs_command.cpp
  simulate_command.cpp simulate_report.cpp ws_command.cpp bop_input.cpp parts_command.cpp)
target_link_libraries(binpick PRIVATE binpick::spec binpick::module binpick::evaluation binpick::subsystems binpick::sim CLI11::CLI11)
# The shipped default cell, for `binpick simulate` without --cell.
target_compile_definitions(binpick PRIVATE BINPICK_DEFAULT_CELL="${PROJECT_SOURCE_DIR}/data/cells/tless_bin.json")
binpick_warnings(binpick)
install(TARGETS binpick RUNTIME DESTINATION bin)
