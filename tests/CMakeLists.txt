# ctest labels: unit (one folder), integration (across folders or through the binpick binary),
# accuracy (fixed-seed synthetic datasets against the issues' thresholds).
# Its own headers ("tests/...") by their path from the repository root; the packages' as "binpick/...".
include_directories(${PROJECT_SOURCE_DIR})
find_package(GTest REQUIRED)
include(GoogleTest)

# binpick_test(NAME <name> LABEL <label> SOURCES ... LIBS ...)
function(binpick_test)
  cmake_parse_arguments(ARG "" "NAME;LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${ARG_NAME} PRIVATE
    BINPICK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    BINPICK_BINARY="$<TARGET_FILE:binpick>"
    BINPICK_BINARY_DIR="${CMAKE_BINARY_DIR}")
  binpick_warnings(${ARG_NAME})
  gtest_discover_tests(${ARG_NAME} PROPERTIES LABELS ${ARG_LABEL} DISCOVERY_TIMEOUT 60)
endfunction()

binpick_test(NAME spec_test LABEL unit
  SOURCES module/spec/json_test.cpp module/spec/validation_test.cpp module/spec/crs_test.cpp
          module/spec/mapping_test.cpp module/spec/interfaces_test.cpp
  LIBS binpick::spec)

binpick_test(NAME module_core_test LABEL unit
  SOURCES module/core/state_machine_test.cpp module/core/state_machine_doc_test.cpp
          module/core/concurrent_state_machine_test.cpp module/core/pick_geometry_test.cpp
  LIBS binpick::module)

binpick_test(NAME sim_gripper_test LABEL integration
  SOURCES module/sim/sim_gripper_test.cpp module/sim/left_parts_test.cpp
  LIBS binpick::sim)

# Each a real simulated run of the module with a scripted event (minutes in all).
binpick_test(NAME scenario_test LABEL integration
  SOURCES module/sim/scenario_test.cpp
  LIBS binpick::sim)

# report.html opened in headless Chromium and its screenshot checked (Debian's python3 + png).
add_test(NAME SimulateReport.ScreenshotShowsSummaryTimelineAndPicks
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/report_screenshot_test.py
          $<TARGET_FILE:binpick> ${CMAKE_BINARY_DIR}/test_model_cache ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(SimulateReport.ScreenshotShowsSummaryTimelineAndPicks PROPERTIES LABELS integration)

binpick_test(NAME cli_test LABEL integration
  SOURCES tools/cli_test.cpp
  LIBS binpick::spec)
add_dependencies(cli_test binpick)

find_package(assimp REQUIRED)
binpick_test(NAME geometry_test LABEL unit
  SOURCES geometry/geometry_test.cpp geometry/parallel_test.cpp geometry/resting_faces_test.cpp geometry/iso_surface_test.cpp
  LIBS binpick::geometry assimp::assimp binpick_pcl::io binpick_pcl::common)

binpick_test(NAME datasets_test LABEL unit
  SOURCES datasets/depth_sensor_test.cpp datasets/bop_test.cpp datasets/settle_test.cpp datasets/part_zoo_test.cpp
  LIBS binpick::datasets)
binpick_test(NAME evaluation_test LABEL unit
  SOURCES evaluation/metrics_test.cpp evaluation/evaluation_test.cpp evaluation/grasp_evaluation_test.cpp
  LIBS binpick::evaluation)
binpick_test(NAME pile_accuracy_test LABEL accuracy
  SOURCES datasets/pile_accuracy_test.cpp
  LIBS binpick::datasets)

# Reads a generated dataset the way the BOP toolkit's readers do (Debian's python3).
add_test(NAME BopToolkitCompat.GeneratedDatasetLoads
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/datasets/bop_toolkit_compat.py
          $<TARGET_FILE:binpick> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(BopToolkitCompat.GeneratedDatasetLoads PROPERTIES LABELS integration)

# The zoo benchmark script end to end on the development set, one small bin per part: every
# part's mesh, bin and evaluation read back into the table (a line it cannot read fails it).
add_test(NAME ZooEval.TheScriptScoresEveryDevelopmentPart
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/zoo_eval.sh --set dev --scenes 1 --parts-per-scene 4 --seed 1
          --out ${CMAKE_CURRENT_BINARY_DIR}/zoo_eval_smoke)
set_tests_properties(ZooEval.TheScriptScoresEveryDevelopmentPart PROPERTIES LABELS integration
  ENVIRONMENT "BINPICK_BUILD_DIR=${CMAKE_BINARY_DIR}"
  PASS_REGULAR_EXPRESSION "\\| block_bosses_70 \\|.*ten best: median over parts [0-9]+ ms"
  FAIL_REGULAR_EXPRESSION "could not read|unknown argument|No such file")

binpick_test(NAME perception_test LABEL unit
  SOURCES perception/pose_estimation_test.cpp perception/symmetry_test.cpp perception/normals_test.cpp
          perception/spatial_hash_test.cpp perception/pose_estimation_stages_test.cpp
  LIBS binpick::perception binpick::evaluation)
binpick_test(NAME subsystems_test LABEL unit
  SOURCES subsystems/work_types_test.cpp subsystems/work_detector_test.cpp
  LIBS binpick::subsystems binpick::evaluation)
find_package(octomap REQUIRED)
binpick_test(NAME occupancy_map_test LABEL unit
  SOURCES perception/occupancy_map_test.cpp
  LIBS binpick::perception binpick::datasets ${OCTOMAP_LIBRARIES})
target_include_directories(occupancy_map_test SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
binpick_test(NAME ws_recognition_test LABEL unit
  SOURCES subsystems/ws_recognition_test.cpp
  LIBS binpick::subsystems binpick::datasets)
binpick_test(NAME surroundings_test LABEL unit
  SOURCES subsystems/surroundings_test.cpp
  LIBS binpick::subsystems binpick::evaluation)
binpick_test(NAME surroundings_accuracy_test LABEL accuracy
  SOURCES subsystems/surroundings_accuracy_test.cpp
  LIBS binpick::subsystems binpick::evaluation)
binpick_test(NAME discharge_test LABEL unit
  SOURCES subsystems/discharge_test.cpp
  LIBS binpick::subsystems binpick::evaluation)
binpick_test(NAME discharge_accuracy_test LABEL accuracy
  SOURCES subsystems/discharge_accuracy_test.cpp
  LIBS binpick::subsystems binpick::evaluation)
binpick_test(NAME detection_accuracy_test LABEL accuracy
  SOURCES perception/detection_accuracy_test.cpp
  LIBS binpick::perception binpick::evaluation)
binpick_test(NAME grasp_accuracy_test LABEL accuracy
  SOURCES subsystems/grasp_accuracy_test.cpp
  LIBS binpick::subsystems binpick::evaluation)
# Real Kinect data (PCL's milk scene): a cross-folder sanity check of I/O and recognition.
binpick_test(NAME milk_real_data_test LABEL integration
  SOURCES subsystems/milk_real_data_test.cpp
  LIBS binpick::subsystems)

binpick_test(NAME cell_test LABEL unit
  SOURCES cell/cell_file_test.cpp
  LIBS binpick::cell)

binpick_test(NAME grasp_test LABEL unit
  SOURCES grasp/graspability_test.cpp grasp/gripper_test.cpp grasp/grasp_generation_test.cpp grasp/grasp_check_test.cpp
  LIBS binpick::grasp)

binpick_test(NAME planning_test LABEL unit
  SOURCES planning/kinematics_test.cpp planning/collision_world_test.cpp planning/joint_planner_test.cpp
          planning/time_parameterization_test.cpp planning/path_blending_test.cpp planning/cartesian_path_test.cpp
          planning/pick_place_test.cpp planning/numeric_ik_test.cpp planning/cell_test.cpp
  LIBS binpick::planning binpick::cell)
binpick_test(NAME occupancy_planning_test LABEL integration
  SOURCES planning/occupancy_planning_test.cpp
  LIBS binpick::subsystems binpick::evaluation)
binpick_test(NAME pick_place_accuracy_test LABEL accuracy
  SOURCES planning/pick_place_accuracy_test.cpp
  LIBS binpick::cell binpick::evaluation)

# The package layering (docs/architecture.md): the repository's includes keep to it, and the
# check refuses a tree that breaks it (a perception source including grasp/, another package's
# internal header, a package header without its binpick/ prefix).
add_test(NAME Architecture.IncludesKeepToTheLayering
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/CheckLayers.cmake)
add_test(NAME Architecture.CheckRefusesAnIncludeAgainstTheLayering
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/architecture/fixture_violation
          -P ${PROJECT_SOURCE_DIR}/cmake/CheckLayers.cmake)
set_tests_properties(Architecture.IncludesKeepToTheLayering PROPERTIES LABELS unit)
set_tests_properties(Architecture.CheckRefusesAnIncludeAgainstTheLayering PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "perception/uses_grasp.cpp: includes \"binpick/grasp/gripper.h\": perception may not use grasp.*planning/uses_internal.cpp: includes \"binpick/grasp/internal/detail.h\": the internal headers of grasp are for grasp only.*tools/bare_include.cpp: includes \"geometry/mesh.h\": write \"binpick/geometry/mesh.h\"")

# The installed library: `cmake --install` of this build, examples/consumer built against it.
add_test(NAME Install.ConsumerBuildsAgainstTheInstalledTree
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_test -P ${CMAKE_CURRENT_SOURCE_DIR}/install/consumer_test.cmake)
set_tests_properties(Install.ConsumerBuildsAgainstTheInstalledTree PROPERTIES LABELS integration TIMEOUT 600)
add_test(NAME Architecture.LinkCheckRefusesALinkAgainstTheLayering
  COMMAND ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/architecture/link_violation
          -B ${CMAKE_CURRENT_BINARY_DIR}/link_violation -G Ninja)
set_tests_properties(Architecture.LinkCheckRefusesALinkAgainstTheLayering PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "binpick::perception \\(perception\\) links binpick::grasp")
