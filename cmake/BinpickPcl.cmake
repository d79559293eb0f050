# PCL without its CMake config. Debian 12's PCLConfig.cmake pulls in VTK, whose config fails
# ("VTK::mpi ... MPI::MPI_C not found") and costs seconds of configure time for visualisation we
# never use. We only need PCL's headers and a few of its libraries, so we import those directly
# as binpick_pcl::<component> targets (headers as SYSTEM, so their warnings stay quiet).
find_path(BINPICK_PCL_INCLUDE_DIR pcl/pcl_config.h PATH_SUFFIXES pcl-1.13 pcl-1.12 REQUIRED)
foreach(component common io kdtree search features registration filters sample_consensus
                  segmentation surface octree)
  find_library(BINPICK_PCL_${component}_LIBRARY pcl_${component})
  if(BINPICK_PCL_${component}_LIBRARY AND NOT TARGET binpick_pcl::${component})
    add_library(binpick_pcl::${component} UNKNOWN IMPORTED)
    set_target_properties(binpick_pcl::${component} PROPERTIES
      IMPORTED_LOCATION "${BINPICK_PCL_${component}_LIBRARY}"
      INTERFACE_INCLUDE_DIRECTORIES "${BINPICK_PCL_INCLUDE_DIR}"
      INTERFACE_SYSTEM_INCLUDE_DIRECTORIES "${BINPICK_PCL_INCLUDE_DIR}")
  endif()
endforeach()
