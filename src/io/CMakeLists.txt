aimpath_module(io
  SOURCES placeholder.cpp
  DEPS aimpath::core
  PRIVATE_DEPS liblzf::liblzf nlohmann_json::nlohmann_json)
