# binpick::module: the module's state machine (spec 2.3) and, later, the orchestration of 2.2.
binpick_library(NAME module
  SOURCES state_machine.cpp
  PUBLIC_DEPS binpick::spec Threads::Threads)
