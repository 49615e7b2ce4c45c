# A project whose stage `early` links the later stage `late`: configuring it must fail
# (tests/architecture/CMakeLists.txt checks the message).
cmake_minimum_required(VERSION 3.25)
project(backward_dependency LANGUAGES NONE)
include(${AIMPATH_MODULE})
set(AIMPATH_STAGES early late)
aimpath_module(early SOURCES early.cpp DEPS aimpath::late)
