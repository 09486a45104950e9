# A tiny downstream project: proves that an installed ssdo is found with
# find_package(ssdo CONFIG) and that ssdo::ssdo carries its include paths.
cmake_minimum_required(VERSION 3.20)
project(ssdo_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(ssdo 0.1 CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE ssdo::ssdo)
