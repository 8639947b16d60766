# A project that uses an installed meshres, as the README shows: built and
# run by the test `install_and_consume` (tests/consumer/run.cmake).
cmake_minimum_required(VERSION 3.20)
project(meshres_consumer LANGUAGES CXX)
find_package(meshres 0.1 CONFIG REQUIRED)
add_executable(meshres_example example.cpp)
target_link_libraries(meshres_example PRIVATE meshres::core meshres::stream)
