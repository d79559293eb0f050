# binpick::sim: the simulated cell (module/sim): the part world, simulated drivers and sensors,
# scripted events and the independent collision checker.
binpick_library(NAME sim
  SOURCES sim_cell.cpp collision_audit.cpp left_parts.cpp sim_run.cpp
  PUBLIC_DEPS binpick::module binpick::datasets binpick::evaluation binpick::subsystems binpick::planning)
