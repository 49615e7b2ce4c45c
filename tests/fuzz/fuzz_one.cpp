// Runs one reader on each file given, under a memory and a time bound: the child process
// of the fuzz tests (fuzz_test.cpp). Usage: fuzz_one KIND FILE...
// For each file: prints "case FILE" on stderr, then reads it. A reader may accept the file
// or reject it with an aimpath::Error (what readers promise); anything else is a defect:
// another exception exits 3 (naming it), running past the per-case time bound is killed by
// SIGALRM, a crash by its signal, running out of the memory bound is std::bad_alloc (3).
#include <sys/resource.h>
#include <sys/time.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

#include "aimpath/arm/arm_model.hpp"
#include "aimpath/cloud/dvl_beams.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/core/file_read.hpp"
#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "aimpath/link_checks/trajectory.hpp"
#include "aimpath/motion/timed_io.hpp"
#include "aimpath/path/targets_io.hpp"
#include "aimpath/path/template_curve.hpp"
#include "aimpath/path/trajectory_io.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define AIMPATH_FUZZ_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define AIMPATH_FUZZ_SANITIZED 1
#endif
#endif

namespace {

using namespace aimpath;

// Per case: the reader's inputs are at most a few hundred kB, so a reader that needs more
// than this is allocating what the file only declares.
constexpr rlim_t kMemoryBytes = rlim_t{1} << 30;
#ifdef AIMPATH_FUZZ_SANITIZED
constexpr int kSecondsPerCase = 60;
#else
constexpr int kSecondsPerCase = 10;
#endif

void read_one(const std::string& kind, const std::filesystem::path& file) {
  if (kind == "cloud") {
    io::read_cloud(file);
  } else if (kind == "mesh") {
    io::read_mesh(file);
  } else if (kind == "targets") {
    path::read_targets_json(file);
  } else if (kind == "traj") {
    path::read_trajectory_json(file);
  } else if (kind == "timed") {
    motion::read_timed_json(file);
  } else if (kind == "dvl") {
    cloud::read_dvl_json(file);
  } else if (kind == "urdf") {
    arm::load_urdf(file);
  } else if (kind == "template") {
    path::read_template_points(file);
  } else if (kind == "received") {  // TIMED or JOINTS as the controller receives them
    const std::string bytes = read_file_bytes(file);
    const std::vector<std::uint8_t> document(bytes.begin(), bytes.end());
    link_checks::check_trajectory(document, "received document");
  } else {
    std::fprintf(stderr, "fuzz_one: unknown kind %s\n", kind.c_str());
    std::exit(2);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: fuzz_one KIND FILE...\n");
    return 2;
  }
#ifndef AIMPATH_FUZZ_SANITIZED
  // The sanitizers reserve terabytes of shadow address space: no address-space limit there.
  const rlimit memory{kMemoryBytes, kMemoryBytes};
  setrlimit(RLIMIT_AS, &memory);
#endif
  const std::string kind = argv[1];
  for (int i = 2; i < argc; ++i) {
    std::fprintf(stderr, "case %s\n", argv[i]);
    alarm(kSecondsPerCase);  // a fresh time bound for each case
    try {
      read_one(kind, argv[i]);
    } catch (const aimpath::Error&) {
      // rejected with a message: what a reader may do
    } catch (const std::exception& e) {
      std::fprintf(stderr, "fuzz_one: %s: not an aimpath::Error: %s\n", argv[i], e.what());
      return 3;
    }
  }
  alarm(0);
  return 0;
}
