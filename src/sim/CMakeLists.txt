# sim: the physical world of the simulator — MuJoCo 2.2.2 bodies (vehicle + the planned
# arm), Fossen hydrodynamics, thrusters, station keeping, arm control (docs/simulator.md).
# The only target that links MuJoCo; not a pipeline stage (it comes after them all).
aimpath_module(sim
  SOURCES
    hydrodynamics.cpp
    current.cpp
    thrusters.cpp
    world.cpp
    arm_control.cpp
    station_keeping.cpp
    closed_loop.cpp
  DEPS aimpath::arm mujoco::mujoco
  PRIVATE_DEPS urdfdom::urdfdom_model)
