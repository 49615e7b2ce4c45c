// main.cpp of a program outside the aimpath tree, built against the installed package by
// check-install.sh with the README's CMakeLists.txt. Argument: the install prefix.
//  - the target on the plane z = -1.5 of a ray at 45° down from the origin is
//    (1.5, 0, -1.5) (Eq. 5);
//  - the link's CRC-32 and datagram API, which take std::span (C++20 from the targets);
//  - the installed share/aimpath/arms/paper_5dof.urdf loads and is the built-in arm.
#include <aimpath/arm/arm_model.hpp>
#include <aimpath/link/crc32.hpp>
#include <aimpath/link/wire.hpp>
#include <aimpath/path/targets.hpp>

#include <array>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <span>
#include <string>

namespace {

int failures = 0;

void check(bool ok, const std::string& what) {
  std::printf("%s: %s\n", ok ? "ok" : "WRONG", what.c_str());
  if (!ok) ++failures;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s INSTALL_PREFIX\n", argv[0]);
    return 2;
  }
  const std::filesystem::path prefix = argv[1];

  aimpath::Plane plane;
  plane.m = aimpath::Vec3(0, 0, -1);
  plane.d = 1.5;
  aimpath::path::Indication ray;
  ray.origin_V = aimpath::Vec3::Zero();
  ray.direction_V = aimpath::Vec3(1, 0, -1);
  const aimpath::Vec3 a = aimpath::path::target_on_plane(plane, ray);
  check((a - aimpath::Vec3(1.5, 0, -1.5)).norm() < 1e-12, "target on the plane");

  const std::array<std::uint8_t, 9> digits{'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  check(aimpath::link::crc32(std::span<const std::uint8_t>(digits)) == 0xCBF43926u, "crc32(\"123456789\")");
  aimpath::link::Header header;
  header.session = 7;
  header.sequence = 42;
  const auto bytes = aimpath::link::encode_datagram(header, digits);
  const auto parsed = aimpath::link::parse_datagram(bytes);
  check(parsed.datagram && parsed.datagram->header.sequence == 42 && parsed.datagram->payload.size() == 9,
        "a datagram encoded and parsed back");

  const std::filesystem::path urdf = prefix / "share/aimpath/arms/paper_5dof.urdf";
  try {
    const aimpath::arm::ArmModel installed = aimpath::arm::load_urdf(urdf);
    check(installed.dof() == 5 && installed.joint_names() == aimpath::arm::paper_arm().joint_names(),
          urdf.string() + " is the built-in 5-DOF arm");
  } catch (const std::exception& e) {
    check(false, urdf.string() + ": " + e.what());
  }
  return failures == 0 ? 0 : 1;
}
