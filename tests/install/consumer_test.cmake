# The installed library as a user gets it: installs this build into a prefix of its own,
# configures and builds examples/consumer against that prefix alone, checks that none of the
# heavy libraries' headers reach the consumer's compile and that binpick's folders reach it
# only under binpick/, and runs it on the shipped cell.
#   cmake -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=... -P tests/install/consumer_test.cmake
cmake_minimum_required(VERSION 3.25)
foreach(v BUILD_DIR SOURCE_DIR WORK_DIR)
  if(NOT ${v})
    message(FATAL_ERROR "give -D${v}=...")
  endif()
endforeach()

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
foreach(f lib/cmake/binpick/binpickConfig.cmake include/binpick/module/spec/types.h include/binpick/cell/cell_file.h
          include/binpick/perception/pose_estimation.h lib/libbinpick_spec.a)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "not installed: ${f}")
  endif()
endforeach()
foreach(f include/binpick/perception/internal include/binpick/perception/pose_estimation)
  if(EXISTS ${prefix}/${f})
    message(FATAL_ERROR "installed but internal: ${f}")
  endif()
endforeach()

run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/consumer -B ${WORK_DIR}/build -G Ninja
    -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=Release -DCMAKE_EXPORT_COMPILE_COMMANDS=ON)
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build)

# The consumer's compile sees binpick, Eigen and nlohmann-json, nothing heavier.
file(READ ${WORK_DIR}/build/compile_commands.json commands)
foreach(heavy pcl opencv ompl fcl octomap embree bullet assimp urdf vtk boost)
  string(TOLOWER "${commands}" lower)
  if(lower MATCHES "-i[^ ]*${heavy}|-isystem [^ ]*${heavy}")
    message(FATAL_ERROR "the consumer's compile includes ${heavy}'s headers:\n${commands}")
  endif()
endforeach()

# binpick's folders reach the consumer only under binpick/: the include path is the prefix's
# include/, never include/binpick/ (where "geometry/..." or "cell/..." would shadow its own).
if(commands MATCHES "${prefix}/include/binpick")
  message(FATAL_ERROR "the consumer's compile has binpick's own folders on its include path:\n${commands}")
endif()

run(${WORK_DIR}/build/consumer ${SOURCE_DIR}/data/cells/tless_bin.json ${SOURCE_DIR}/examples/work_commands.json)
message(STATUS "consumer ran:\n${last_output}")
foreach(expected "gripper suction_10mm" "robot gripper robotiq_2f85_class, home of 6 joints" "work type 19: " "valid")
  string(FIND "${last_output}" "${expected}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "the consumer's output lacks \"${expected}\":\n${last_output}")
  endif()
endforeach()
