# link: the UDP protocol to the arm's controller (docs/protocol.md): wire format, setpoint
# stream, sender and reference controller, and the reader of the documents it carries
# (what needs no arm model). The arm-aware checks of the receiving side are link_checks'.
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
  DEPS aimpath::core
  PRIVATE_DEPS aimpath::common)
