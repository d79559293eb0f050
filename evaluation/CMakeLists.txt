# binpick::evaluation: scores against the ground truth. Pose metrics (MSSD, MSPD, average
# recall) and the image-by-image pose evaluation of a dataset; the ground-truth grasp evaluator
# and scorer (would a grasp hold the part at its true pose); pick-and-place problems on settled
# piles for the planner. FCL stays private.
find_package(fcl REQUIRED)
binpick_library(NAME evaluation
  SOURCES metrics.cpp evaluation.cpp grasp_evaluation.cpp pick_problems.cpp
  PUBLIC_DEPS binpick::spec binpick::geometry binpick::grasp binpick::planning binpick::datasets
  PRIVATE_DEPS fcl)
