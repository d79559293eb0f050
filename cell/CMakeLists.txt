# binpick::cell: the cell file, read once and strictly into the pieces the other packages take
# (grippers, the robot and the cell's boxes, the work type entries), and the writer of
# registered grasps back into it.
binpick_library(NAME cell
  SOURCES cell_file.cpp grippers.cpp planning_cell.cpp work_types.cpp detection_params.cpp
          registered_grasps_writer.cpp internal/fields.cpp
  PUBLIC_DEPS binpick::spec binpick::geometry binpick::perception binpick::grasp binpick::planning)
