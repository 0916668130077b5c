# A separate project that uses an installed Pelt the way another renderer would.
cmake_minimum_required(VERSION 3.25)
project(pelt_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(pelt CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE pelt::bake pelt::engine)
