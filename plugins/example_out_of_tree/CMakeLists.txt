# An out-of-tree contact law, built against an installed Firn:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<firn install prefix> && cmake --build build
#   FIRN_PLUGIN_PATH=$PWD/build firn run my_scene.lua     (the scene says contact = "example_linear")
# Not part of the main build: tests/scripts/out_of_tree_plugin.cmake builds and loads it.
cmake_minimum_required(VERSION 3.16)
project(firn_example_plugin LANGUAGES CXX)
find_package(firn REQUIRED)
firn_add_plugin(example_linear example_linear.cpp)
