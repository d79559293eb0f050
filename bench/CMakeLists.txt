# Google Benchmark binaries; each runs its baseline in the same process on the same data.
# Its own headers ("bench/...") by their path from the repository root; the packages' as "binpick/...".
include_directories(${PROJECT_SOURCE_DIR})
find_package(benchmark REQUIRED)
add_executable(bench_spec bench_spec.cpp)
target_link_libraries(bench_spec PRIVATE binpick::spec benchmark::benchmark)

find_package(embree 3 REQUIRED)
add_executable(bench_datasets bench_datasets.cpp)
target_link_libraries(bench_datasets PRIVATE binpick::datasets embree benchmark::benchmark)
target_compile_definitions(bench_datasets PRIVATE BINPICK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

find_package(OpenCV REQUIRED COMPONENTS core surface_matching)
add_executable(bench_perception bench_perception.cpp)
target_link_libraries(bench_perception PRIVATE binpick::perception binpick::evaluation ${OpenCV_LIBS} benchmark::benchmark)
target_compile_definitions(bench_perception PRIVATE BINPICK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_grasp bench_grasp.cpp)
target_link_libraries(bench_grasp PRIVATE binpick::grasp binpick::evaluation benchmark::benchmark)
target_compile_definitions(bench_grasp PRIVATE BINPICK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

find_package(octomap REQUIRED)
add_executable(bench_ws bench_ws.cpp)
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
target_link_libraries(bench_ws PRIVATE binpick::subsystems binpick::evaluation ${OCTOMAP_LIBRARIES} ${OpenCV_LIBS} benchmark::benchmark)
target_include_directories(bench_ws SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_compile_definitions(bench_ws PRIVATE BINPICK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_planning bench_planning.cpp)
target_link_libraries(bench_planning PRIVATE binpick::cell binpick::evaluation benchmark::benchmark)
target_compile_definitions(bench_planning PRIVATE BINPICK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
