# binpick::datasets: the synthetic Embree depth sensor, physics-settled piles and pallets,
# BOP-format datasets, the ground-truth grasp evaluator, pick-and-place problems. Embree, Bullet, OpenCV and FCL stay
# private.
find_package(embree 3 REQUIRED)
find_package(fcl REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc)
find_path(BINPICK_BULLET_INCLUDE_DIR btBulletDynamicsCommon.h PATH_SUFFIXES bullet REQUIRED)
foreach(lib BulletDynamics BulletCollision LinearMath HACD)
  find_library(BINPICK_${lib}_LIBRARY ${lib} REQUIRED)
endforeach()
binpick_library(NAME datasets
  SOURCES depth_sensor.cpp scenes.cpp bop.cpp generate.cpp visualize.cpp metrics.cpp evaluation.cpp
          grasp_evaluation.cpp person.cpp pick_problems.cpp
  PUBLIC_DEPS binpick::geometry binpick::grasp binpick::planning
  PRIVATE_DEPS fcl embree ${OpenCV_LIBS} ${BINPICK_BulletDynamics_LIBRARY}
               ${BINPICK_BulletCollision_LIBRARY} ${BINPICK_HACD_LIBRARY}
               ${BINPICK_LinearMath_LIBRARY})
target_include_directories(binpick_datasets SYSTEM PRIVATE ${BINPICK_BULLET_INCLUDE_DIR})
