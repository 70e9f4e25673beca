# A C++ program built against an installed sinscal only (find_package(sinscal) with
# CMAKE_PREFIX_PATH=PREFIX): reads a shipped sequence with sinscal::io and prints its length.
cmake_minimum_required(VERSION 3.20)
project(sinscal_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(sinscal REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE sinscal::io)
