aimpath_test(io_tests
  SOURCES
    dispatch_test.cpp
    load_transform_test.cpp
    obj_test.cpp
    pcd_test.cpp
    ply_test.cpp
    real_data_test.cpp
    stl_test.cpp
    truncation_test.cpp
    xyz_test.cpp
  DEPS aimpath::io liblzf::liblzf)
