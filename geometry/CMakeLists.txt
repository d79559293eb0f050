# binpick::geometry: meshes and clouds as our own types, their files, depth <-> cloud, cropping.
# assimp and PCL (LZF only) stay private.
find_package(assimp REQUIRED)
binpick_library(NAME geometry
  SOURCES mesh.cpp cloud_io.cpp point_cloud.cpp depth_image.cpp parallel.cpp resting_faces.cpp iso_surface.cpp
  PUBLIC_DEPS binpick::spec Threads::Threads
  PRIVATE_DEPS assimp::assimp binpick_pcl::io)
