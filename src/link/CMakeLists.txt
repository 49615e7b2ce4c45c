# link: the UDP protocol to the arm's controller (docs/protocol.md): wire format, setpoint
# stream, sender and reference controller, and the receiving side's trajectory checks
# (the arm and motion stages' validation, run again).
aimpath_module(link
  SOURCES
    crc32.cpp
    wire.cpp
    setpoint.cpp
    stream.cpp
    udp_socket.cpp
    controller.cpp
    sender.cpp
    document.cpp
    trajectory.cpp
  DEPS aimpath::core aimpath::arm
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
