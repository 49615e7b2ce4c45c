# link: the UDP protocol to the arm's controller (docs/protocol.md): wire format, setpoint
# stream, sender and reference controller.
aimpath_module(link
  SOURCES
    crc32.cpp
    wire.cpp
    setpoint.cpp
    udp_socket.cpp
    controller.cpp
    sender.cpp
    document.cpp
  DEPS aimpath::core
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
