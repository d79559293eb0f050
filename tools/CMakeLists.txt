# The `binpick` command line: the composition root that wires concrete subsystems together.
find_package(CLI11 REQUIRED)
add_executable(binpick binpick.cpp validate_command.cpp detect_command.cpp dataset_command.cpp dataset_eval.cpp grasp_command.cpp docs_command.cpp)
target_link_libraries(binpick PRIVATE binpick::spec binpick::module binpick::datasets binpick::perception CLI11::CLI11)
binpick_warnings(binpick)
