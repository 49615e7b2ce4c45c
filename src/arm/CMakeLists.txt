# arm: URDF arm models, kinematics, IK, joint trajectories and their validation (paper §6).
aimpath_module(arm
  SOURCES
    urdf.cpp
    paper_arm.cpp
    kinematics.cpp
    ik.cpp
    joint_trajectory.cpp
    validation.cpp
    reach.cpp
    joints_io.cpp
    motion_plan.cpp
    time_optimal.cpp
    approach.cpp
    place.cpp
  DEPS aimpath::motion
  PRIVATE_DEPS aimpath::common urdfdom::urdfdom_model)
