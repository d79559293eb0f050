# binpick::sensor: where depth frames come from (the DepthSource interface every subsystem that
# looks at the cell takes) and the description of a sensor fixed in the cell.
binpick_library(NAME sensor
  SOURCES fixed_sensor.cpp
  PUBLIC_DEPS binpick::spec binpick::geometry)
