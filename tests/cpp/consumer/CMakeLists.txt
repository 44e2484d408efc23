# A program outside the source tree that uses an installed beltcore (tests/cpp/consumer.cmake
# configures, builds and runs it against a temporary install prefix).
cmake_minimum_required(VERSION 3.20)
project(beltcore_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(beltcore 0.1 REQUIRED)
add_executable(beltcore_consumer consumer.cpp)
target_link_libraries(beltcore_consumer PRIVATE beltcore::model)
