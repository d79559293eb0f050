# A project of one's own that uses an installed binpick:
#   cmake --install build --prefix /opt/binpick
#   cmake -S examples/consumer -B /tmp/consumer -DCMAKE_PREFIX_PATH=/opt/binpick && cmake --build /tmp/consumer
#   /tmp/consumer/consumer data/cells/tless_bin.json examples/work_commands.json
cmake_minimum_required(VERSION 3.25)
project(binpick_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(binpick 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE binpick::subsystems)
