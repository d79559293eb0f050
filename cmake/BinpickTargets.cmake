# Helpers shared by every folder's CMakeLists.

# Warnings we hold our own code to; third-party headers come in as SYSTEM and stay quiet.
function(binpick_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                           -Wold-style-cast -Woverloaded-virtual)
  if(BINPICK_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# binpick_library(NAME <name> SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# One library per folder (DESIGN.md), aliased binpick::<name>. Headers are included from the
# repository root ("module/spec/types.h"), so the root is the public include directory.
function(binpick_library)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(binpick_${ARG_NAME} STATIC ${ARG_SOURCES})
  add_library(binpick::${ARG_NAME} ALIAS binpick_${ARG_NAME})
  target_include_directories(binpick_${ARG_NAME} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(binpick_${ARG_NAME} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  set_target_properties(binpick_${ARG_NAME} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  binpick_warnings(binpick_${ARG_NAME})
endfunction()
