# examples/custom_trainer: a downstream project with its own RL trainer (REINFORCE) driven by vild's
# training loop on Pendulum-v0. Build against an installed vild:
#   cmake -S examples/custom_trainer -B build-example -DCMAKE_PREFIX_PATH=<prefix> && cmake --build build-example
cmake_minimum_required(VERSION 3.16)
project(vild_example_custom_trainer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(vild 0.1 REQUIRED COMPONENTS core)

add_executable(custom_trainer main.cc)
target_link_libraries(custom_trainer PRIVATE vild::core)
