aimpath_module(io
  SOURCES
    detail.cpp
    dispatch.cpp
    load_transform.cpp
    mesh_build.cpp
    obj_reader.cpp
    pcd_reader.cpp
    ply_reader.cpp
    ply_writer.cpp
    stl_reader.cpp
    xyz_reader.cpp
  DEPS aimpath::core
  PRIVATE_DEPS liblzf::liblzf)
