# binpick::datasets: the synthetic Embree depth sensor, physics-settled piles and pallets,
# BOP-format datasets, a walking person, pictures. Embree, Bullet and OpenCV stay private.
find_package(embree 3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc)
find_path(BINPICK_BULLET_INCLUDE_DIR btBulletDynamicsCommon.h PATH_SUFFIXES bullet REQUIRED)
foreach(lib BulletDynamics BulletCollision LinearMath HACD)
  find_library(BINPICK_${lib}_LIBRARY ${lib} REQUIRED)
endforeach()
binpick_library(NAME datasets
  SOURCES depth_sensor.cpp scenes.cpp bop.cpp generate.cpp visualize.cpp person.cpp part_zoo.cpp
  PUBLIC_DEPS binpick::spec binpick::geometry
  PRIVATE_DEPS embree ${OpenCV_LIBS} ${BINPICK_BulletDynamics_LIBRARY}
               ${BINPICK_BulletCollision_LIBRARY} ${BINPICK_HACD_LIBRARY}
               ${BINPICK_LinearMath_LIBRARY})
target_include_directories(binpick_datasets SYSTEM PRIVATE ${BINPICK_BULLET_INCLUDE_DIR})
