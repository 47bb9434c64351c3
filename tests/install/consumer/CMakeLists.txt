# A C++ user's project against an installed diffeocert: find_package, link, run.
cmake_minimum_required(VERSION 3.20)
project(diffeocert_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(diffeocert 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE diffeocert::diffeocert)
