// Seeded fuzz tests of every reader: valid files (written here, by the built `aimpath`, or
// the real scans) mutated by byte flips, truncation, hostile numbers, repeated and deleted
// ranges and deep nesting, each read by fuzz_one in a child process under a memory and a
// time bound. A reader may accept a mutated file or reject it with an aimpath::Error; a
// crash, another exception, running out of memory or out of time fails the case, which is
// kept (named in the failure) to be read again.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "fuzz_mutate.hpp"

extern char** environ;

namespace aimpath::fuzz {
namespace {

namespace fs = std::filesystem;

#if defined(__SANITIZE_ADDRESS__)
constexpr int kCases = 12;  // ~10x slower under the sanitizers
#else
constexpr int kCases = 120;
#endif

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void spit(const fs::path& path, const std::string& bytes) { std::ofstream(path, std::ios::binary) << bytes; }

// Runs a program with stdout and stderr to files; returns its wait status (killed after
// limit). Every wait bounded.
int run(const std::vector<std::string>& args, const fs::path& out, const fs::path& err,
        std::chrono::seconds limit = std::chrono::seconds(600)) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<std::string> storage = args;
  std::vector<char*> argv;
  for (std::string& s : storage) argv.push_back(s.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int spawned = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) return -1;
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (::waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return -2;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return status;
}

// The seed files, made once for the suite in a folder that outlives it only on failure.
class Seeds {
 public:
  static const Seeds& get() {
    static const Seeds seeds;
    return seeds;
  }
  fs::path dir;
  bool ok = false;
  std::string problem;

 private:
  Seeds() {
    dir = fs::temp_directory_path() / ("aimpath_fuzz_seeds_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    const auto cli = [&](const std::vector<std::string>& args) {
      std::vector<std::string> all{AIMPATH_CLI};
      all.insert(all.end(), args.begin(), args.end());
      const int status = run(all, dir / ".out", dir / ".err");
      if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0)) problem += args[0] + ": " + slurp(dir / ".err");
    };
    const std::string d = (dir / "demo").string();
    cli({"demo", "--out", d});
    cli({"smooth", d + "/traj_flat.json", "--speed", "0.05", "-o", (dir / "timed.json").string()});
    cli({"ik", (dir / "timed.json").string(), "--slow-down", "-o", (dir / "joints.json").string()});
    // Small hand-written files of the formats the demo does not write.
    spit(dir / "ascii.ply",
         "ply\nformat ascii 1.0\ncomment a tetrahedron\nelement vertex 4\nproperty float x\nproperty float y\n"
         "property float z\nproperty float nx\nproperty float ny\nproperty float nz\nelement face 4\n"
         "property list uchar int vertex_indices\nend_header\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n"
         "0 0 1 0 0 1\n3 0 1 2\n3 0 1 3\n3 1 2 3\n3 0 2 3\n");
    spit(dir / "tetra.obj", "# tetrahedron\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvn 0 0 1\nf 1 2 3\nf 1//1 2//1 4//1\n"
                            "f -4/1 -3/2 -2/3\nf 1 3 4\n");
    spit(dir / "ascii.stl",
         "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n"
         "facet normal 0 0 1\nouter loop\nvertex 1 0 0\nvertex 1 1 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n");
    {
      std::string stl(80, ' ');
      const std::uint32_t n = 2;
      stl.append(reinterpret_cast<const char*>(&n), 4);
      const float tris[2][12] = {{0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1, 0}};
      for (const auto& t : tris) {
        stl.append(reinterpret_cast<const char*>(t), sizeof t);
        stl.append(2, '\0');
      }
      spit(dir / "binary.stl", stl);
    }
    spit(dir / "cloud.xyz", "# x y z\n0 0 -1\n0.1 0 -1.01\n0 0.1 -0.99\n0.1 0.1 -1\n0.05,0.05,-1.02\n");
    {
      // A binary PCD: x y z float32 and an rgb field, 2 x 2 organized.
      std::string pcd = "VERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 2\nHEIGHT 2\n"
                        "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA binary\n";
      const float pts[4][4] = {{0, 0, 1, 0}, {0.1f, 0, 1, 0}, {0, 0.1f, 1, 0}, {0.1f, 0.1f, 1.1f, 0}};
      pcd.append(reinterpret_cast<const char*>(pts), sizeof pts);
      spit(dir / "binary.pcd", pcd);
    }
    spit(dir / "template.csv", "x,y\n0,0\n0.1,0.02\n0.2,-0.01\n0.3,0\n");
    ok = problem.empty();
  }
};

struct Format {
  const char* name;
  const char* kind;  // fuzz_one's reader
  const char* seed;  // a file in Seeds::dir, or "real:<file>" in the real scans
  Syntax syntax;
};

std::ostream& operator<<(std::ostream& out, const Format& f) { return out << f.name; }

class FuzzReader : public ::testing::TestWithParam<Format> {};

TEST_P(FuzzReader, MutatedFilesAreReadOrRejectedWithinBounds) {
  const Format& format = GetParam();
  const Seeds& seeds = Seeds::get();
  ASSERT_TRUE(seeds.ok) << seeds.problem;
  const std::string seed_name = format.seed;
  const fs::path seed_path = seed_name.rfind("real:", 0) == 0  ? fs::path(AIMPATH_REAL_DATA) / seed_name.substr(5)
                             : seed_name.rfind("src:", 0) == 0 ? fs::path(AIMPATH_SOURCE_DIR) / seed_name.substr(4)
                                                               : seeds.dir / seed_name;
  const std::string seed = slurp(seed_path);
  ASSERT_FALSE(seed.empty()) << seed_path;

  const fs::path cases = seeds.dir / (std::string("cases_") + format.name);
  fs::remove_all(cases);
  fs::create_directories(cases);
  // Deterministic: the seed of each case is its index and the format's name.
  std::vector<std::string> args{AIMPATH_FUZZ_ONE, format.kind};
  std::vector<std::string> descriptions;
  const std::string extension = seed_path.extension().string();
  for (int k = 0; k < kCases; ++k) {
    std::seed_seq seq{static_cast<unsigned>(k), static_cast<unsigned>(std::hash<std::string>{}(format.name))};
    std::mt19937_64 rng(seq);
    Mutation m = mutate(seed, format.syntax, rng);
    const fs::path file = cases / ("case" + std::to_string(k) + extension);
    spit(file, m.bytes);
    args.push_back(file.string());
    descriptions.push_back(m.description);
  }
  // The seed itself must be read.
  const fs::path plain = cases / ("seed" + extension);
  spit(plain, seed);
  args.push_back(plain.string());
  descriptions.push_back("the seed, unmutated");

  const fs::path err = cases / ".stderr";
  const int status = run(args, cases / ".stdout", err);
  const std::string log = slurp(err);
  const auto last = log.rfind("case ");
  const std::string failing = last == std::string::npos ? "" : log.substr(last + 5, log.find('\n', last) - last - 5);
  std::string description;
  for (std::size_t i = 2; i < args.size(); ++i)
    if (args[i] == failing) description = descriptions[i - 2];
  const bool passed = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  EXPECT_TRUE(passed) << format.name << ": "
                      << (status == -2                ? "timed out"
                          : WIFSIGNALED(status)       ? "killed by signal " + std::to_string(WTERMSIG(status)) +
                                                            (WTERMSIG(status) == SIGALRM ? " (time bound)" : "")
                                                      : "exit " + std::to_string(WEXITSTATUS(status)))
                      << " on " << failing << " (" << description << ")\n"
                      << log.substr(log.size() > 2000 ? log.size() - 2000 : 0);
  if (passed) fs::remove_all(cases);
}

// The seeds folder goes when every case passed.
class SeedsCleanup : public ::testing::Environment {
 public:
  void TearDown() override {
    if (!::testing::UnitTest::GetInstance()->Failed()) {
      std::error_code ec;
      fs::remove_all(fs::temp_directory_path() / ("aimpath_fuzz_seeds_" + std::to_string(::getpid())), ec);
    }
  }
};
const auto* const kCleanup = ::testing::AddGlobalTestEnvironment(new SeedsCleanup);

INSTANTIATE_TEST_SUITE_P(
    Readers, FuzzReader,
    ::testing::Values(Format{"PlyBinaryCloud", "cloud", "demo/scan.ply", Syntax::kBinary},
                      Format{"PlyBinaryOrganized", "cloud", "demo/scan_organized.ply", Syntax::kBinary},
                      Format{"PlyBinaryMesh", "mesh", "demo/mesh.ply", Syntax::kBinary},
                      Format{"PlyBinaryRealMesh", "mesh", "real:cube.ply", Syntax::kBinary},
                      Format{"PlyAsciiMesh", "mesh", "ascii.ply", Syntax::kText},
                      Format{"PlyAsciiCloud", "cloud", "ascii.ply", Syntax::kText},
                      Format{"PcdAscii", "cloud", "real:sac_plane_test.pcd", Syntax::kText},
                      Format{"PcdBinary", "cloud", "binary.pcd", Syntax::kBinary},
                      Format{"PcdBinaryCompressed", "cloud", "real:milk.pcd", Syntax::kBinary},
                      Format{"Xyz", "cloud", "cloud.xyz", Syntax::kText},
                      Format{"Obj", "mesh", "tetra.obj", Syntax::kText},
                      Format{"StlAscii", "mesh", "ascii.stl", Syntax::kText},
                      Format{"StlBinary", "mesh", "binary.stl", Syntax::kBinary},
                      Format{"TemplateCsv", "template", "template.csv", Syntax::kText},
                      Format{"UrdfXml", "urdf", "src:data/arms/paper_5dof.urdf", Syntax::kXml},
                      Format{"TargetsJson", "targets", "demo/targets_transect.json", Syntax::kJson},
                      Format{"TargetsCameraJson", "targets", "demo/targets_flat.json", Syntax::kJson},
                      Format{"TrajJson", "traj", "demo/traj_transect.json", Syntax::kJson},
                      Format{"TimedJson", "timed", "timed.json", Syntax::kJson},
                      Format{"TimedReceived", "received", "timed.json", Syntax::kJson},
                      Format{"JointsReceived", "received", "joints.json", Syntax::kJson},
                      Format{"DvlJson", "dvl", "demo/dvl.json", Syntax::kJson}),
    [](const ::testing::TestParamInfo<Format>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace aimpath::fuzz
