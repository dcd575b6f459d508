# Embedding Tendril in another program: this project builds against an installed Tendril
# (cmake --install build --prefix PREFIX; then cmake -DCMAKE_PREFIX_PATH=PREFIX).
cmake_minimum_required(VERSION 3.25)
project(TendrilEmbedExample LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(Tendril REQUIRED)
add_executable(finger_control finger_control.cpp)
target_link_libraries(finger_control PRIVATE Tendril::tendril)
