# Helpers shared by every folder's CMakeLists.

# Warnings we hold our own code to; third-party headers come in as SYSTEM and stay quiet.
function(binpick_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                           -Wold-style-cast -Woverloaded-virtual)
  if(BINPICK_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# binpick_library(NAME <name> SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...]
#                 [HEADERS_EXCLUDE <folder> ...])
# One library per package folder (docs/architecture.md), aliased binpick::<name>. Headers are
# included as "binpick/<folder>/<file>.h", in the build tree as installed: the build tree's
# include/binpick/ holds one link per package folder (binpick_link_package_headers), and that
# is the only include path a library gives. Installed, the library goes to lib/ in the export
# set binpickTargets (binpick::<name> again), and the folder's public headers to
# include/binpick/<folder>/, without its internal/ headers and the HEADERS_EXCLUDE subfolders.
function(binpick_library)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS;HEADERS_EXCLUDE" ${ARGN})
  add_library(binpick_${ARG_NAME} STATIC ${ARG_SOURCES})
  add_library(binpick::${ARG_NAME} ALIAS binpick_${ARG_NAME})
  target_include_directories(binpick_${ARG_NAME} PUBLIC $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
                                                        $<INSTALL_INTERFACE:include>)
  target_link_libraries(binpick_${ARG_NAME} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  set_target_properties(binpick_${ARG_NAME} PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME ${ARG_NAME})
  binpick_warnings(binpick_${ARG_NAME})
  install(TARGETS binpick_${ARG_NAME} EXPORT binpickTargets ARCHIVE DESTINATION lib)
  file(RELATIVE_PATH folder ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  set(excluded PATTERN internal EXCLUDE)
  foreach(sub IN LISTS ARG_HEADERS_EXCLUDE)
    list(APPEND excluded PATTERN ${sub} EXCLUDE)
  endforeach()
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION include/binpick/${folder}
          FILES_MATCHING PATTERN "*.h" ${excluded})
endfunction()

# The build tree's include/binpick/<top folder> -> the source folder, for every top folder of
# the packages in cmake/BinpickLayers.cmake: "binpick/geometry/mesh.h" resolves to the source
# file itself, so editors, diagnostics and ccache see the real path's contents.
function(binpick_link_package_headers)
  include(${CMAKE_CURRENT_FUNCTION_LIST_DIR}/BinpickLayers.cmake)
  file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/include/binpick)
  set(tops "")
  foreach(pkg IN LISTS BINPICK_PACKAGES)
    string(REGEX REPLACE "/.*" "" top "${pkg}")
    list(APPEND tops ${top})
  endforeach()
  list(REMOVE_DUPLICATES tops)
  foreach(top IN LISTS tops)
    set(link ${PROJECT_BINARY_DIR}/include/binpick/${top})
    if(NOT IS_SYMLINK ${link})
      file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${top} ${link} SYMBOLIC)
    endif()
  endforeach()
endfunction()

# The link check: every binpick:: library a package's target links (publicly or privately) is
# one the package may use (cmake/BinpickLayers.cmake). Called once all targets exist; a target
# that links against a package above it stops the configuration.
function(binpick_check_links)
  include(${CMAKE_CURRENT_FUNCTION_LIST_DIR}/BinpickLayers.cmake)
  set(problems "")
  foreach(pkg IN LISTS BINPICK_PACKAGES)
    set(name ${BINPICK_PACKAGE_TARGET_${pkg}})
    set(allowed "")
    foreach(u IN LISTS BINPICK_USES_${pkg})
      list(APPEND allowed binpick::${BINPICK_PACKAGE_TARGET_${u}})
    endforeach()
    get_target_property(links binpick_${name} LINK_LIBRARIES)
    foreach(l IN LISTS links)
      if(l MATCHES "^binpick::" AND NOT l IN_LIST allowed)
        list(APPEND problems "binpick::${name} (${pkg}) links ${l}")
      endif()
    endforeach()
  endforeach()
  if(problems)
    string(REPLACE ";" "\n  " text "${problems}")
    message(FATAL_ERROR "links against the package layering (cmake/BinpickLayers.cmake):\n  ${text}")
  endif()
endfunction()
