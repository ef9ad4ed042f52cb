# Out-of-tree laws, built against an installed Firn (docs/plugins.md):
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<firn install prefix> && cmake --build build
#   FIRN_PLUGIN_PATH=$PWD/build firn run my_scene.lua
# (the scene says contact = "example_linear", or sim:bond { law = "example_tension_bond", ... }).
# Not part of the main build: tests/scripts/out_of_tree_plugin.cmake builds and loads them.
cmake_minimum_required(VERSION 3.16)
project(firn_example_plugin LANGUAGES CXX)
find_package(firn REQUIRED)
firn_add_plugin(example_linear example_linear.cpp)
firn_add_plugin(example_tension_bond example_tension_bond.cpp)
