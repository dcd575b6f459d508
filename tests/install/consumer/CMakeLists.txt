# A separate project that uses an installed Tendril through find_package.
cmake_minimum_required(VERSION 3.25)
project(TendrilConsumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(Tendril REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE Tendril::engine)
