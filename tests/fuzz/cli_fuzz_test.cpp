// Seeded fuzz test of every command-line option: each option of each command, given a
// hostile value (empty, signs, 5e-324, 1e308, nan, inf, a 10,000-digit number, bytes that
// are not UTF-8, a list, a folder, a device) on an otherwise valid command line, must end
// within the run's time bound with a documented outcome: exit 0, or 2 to 5 with one line
// on stderr starting "aimpath: " — never an internal error (1), a signal or a hang.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <sys/sysmacros.h>

#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "cli_fixture.hpp"

namespace aimpath {
namespace {

using testing_cli::CliFixture;
using testing_cli::Outcome;
using testing_cli::spit;

#if defined(__SANITIZE_ADDRESS__)
constexpr std::size_t kValuesPerOption = 2;
#else
constexpr std::size_t kValuesPerOption = 5;
#endif

const std::vector<std::string>& hostile_values() {
  static const std::vector<std::string> values{
      "", "0", "-1", "-0", "5e-324", "1e-308", "1e-7", "1e308", "-1e308", "nan", "inf", "-inf",
      "9223372036854775809", std::string(10000, '7'), "\xff\xfe\x01", "1,2,3", "1 2 3 4 5 6", "a b",
      "-", "--", std::string(5000, 'x'), "/", ".", "{dir}/null", "{dir}/full", "0,0,0", "65536"};
  return values;
}

struct CommandLine {
  std::vector<std::string> base;     // a valid command line, {dir} standing for the folder
  std::vector<std::string> options;  // every option it takes a value for
};

class CliFuzz : public CliFixture {
 protected:
  void SetUp() override {
    CliFixture::SetUp();
    // Devices as nodes in the folder (where the test may make them): a writer that replaced
    // a device would replace these, not the system's.
    ::mknod(path("null").c_str(), S_IFCHR | 0666, makedev(1, 3));
    ::mknod(path("full").c_str(), S_IFCHR | 0666, makedev(1, 7));
    std::ostringstream ply;
    ply << "ply\nformat ascii 1.0\nelement vertex 121\nproperty double x\nproperty double y\nproperty double z\n"
           "end_header\n";
    for (int i = 0; i <= 10; ++i)
      for (int j = 0; j <= 10; ++j) ply << 0.1 * i << ' ' << 0.1 * j << ' ' << -1.0 - 0.02 * ((i + j) % 2) << '\n';
    spit(path("bottom.ply"), ply.str());
    spit(path("targets.json"),
         R"({"rays":[{"origin":[0,0,0],"direction":[0.3,0.5,-1]},{"origin":[0,0,0],"direction":[0.7,0.5,-1]}]})");
    spit(path("dvl.json"), R"({"beams":[{"origin":[0,0,0],"direction":[0.3,0.3,-1],"range":1.2},)"
                           R"({"origin":[0,0,0],"direction":[-0.3,0.3,-1],"range":1.2},)"
                           R"({"origin":[0,0,0],"direction":[0.3,-0.3,-1],"range":1.2}]})");
    ASSERT_EQ(run({"plan", "--surface", path("bottom.ply"), "--targets", path("targets.json"), "--mode", "flat",
                   "--step", "0.05", "-o", path("traj.json")})
                  .exit_code,
              0);
    ASSERT_EQ(run({"smooth", path("traj.json"), "--speed", "0.05", "-o", path("timed.json")}).exit_code, 0);
  }

  std::vector<std::string> expand(const std::vector<std::string>& args) const {
    std::vector<std::string> out;
    for (std::string a : args) {
      const auto at = a.find("{dir}");
      if (at != std::string::npos) a.replace(at, 5, dir_.string());
      out.push_back(a);
    }
    return out;
  }

  void fuzz(const CommandLine& command) {
    const auto& values = hostile_values();
    for (const std::string& option : command.options) {
      // Deterministic per option: the same values every run.
      std::seed_seq seq(option.begin(), option.end());
      std::mt19937_64 rng(seq);
      for (std::size_t k = 0; k < kValuesPerOption; ++k) {
        const std::string value = expand({values[rng() % values.size()]})[0];
        std::vector<std::string> args = expand(command.base);
        // Replace the option's value when the base line has it, else add it.
        bool replaced = false;
        for (std::size_t i = 0; i + 1 < args.size(); ++i)
          if (args[i] == option) {
            args[i + 1] = value;
            replaced = true;
          }
        if (!replaced) {
          args.push_back(option);
          args.push_back(value);
        }
        SCOPED_TRACE(args[0] + " " + option + " '" + value.substr(0, 40) + "'");
        const Outcome r = run(args);
        EXPECT_TRUE(r.exit_code == 0 || (r.exit_code >= 2 && r.exit_code <= 5))
            << "exit " << r.exit_code << ": " << r.err.substr(0, 500);
        if (r.exit_code != 0) {
          EXPECT_EQ(r.err.rfind("aimpath: ", 0), 0u) << r.err.substr(0, 500);
          EXPECT_LT(r.err.size(), 2200u);
        }
      }
    }
  }
};

TEST_F(CliFuzz, Plane) {
  fuzz({{"plane", "{dir}/bottom.ply"}, {"--transform", "--threshold", "--seed", "--flat-rms"}});
  fuzz({{"plane", "--dvl", "{dir}/dvl.json"}, {"--dvl", "--flat-rms"}});
}

TEST_F(CliFuzz, Mesh) {
  fuzz({{"mesh", "{dir}/bottom.ply", "-o", "{dir}/m.ply"},
        {"-o", "--method", "--max-edge", "--voxel", "--outliers", "--view", "--sensor", "--discontinuity",
         "--transform"}});
}

TEST_F(CliFuzz, Plan) {
  fuzz({{"plan", "--surface", "{dir}/bottom.ply", "--targets", "{dir}/targets.json", "-o", "{dir}/t.json"},
        {"--surface", "--targets", "--mode", "--step", "--orientation", "--normal-radius", "--smooth-radius",
         "--tool-radius", "--standoff", "--flat-rms", "--transform", "--targets-frame", "-o", "--csv", "--svg",
         "--max-edge", "--voxel"}});
  fuzz({{"plan", "--surface", "{dir}/bottom.ply", "--targets", "{dir}/targets.json", "--mode", "template",
         "--template", "0.02*sin(20*x)", "-o", "{dir}/t.json"},
        {"--template", "--template-length", "--step"}});
}

TEST_F(CliFuzz, SmoothReachIk) {
  fuzz({{"smooth", "{dir}/traj.json", "--speed", "0.05", "-o", "{dir}/s.json"},
        {"--speed", "--accel", "--rate", "--tolerance", "-o", "--csv"}});
  fuzz({{"reach", "{dir}/traj.json"}, {"--arm", "--tool-link", "--mount", "-o", "--csv"}});
  fuzz({{"ik", "{dir}/timed.json", "--slow-down", "-o", "{dir}/j.json"},
        {"--arm", "--mount", "--current", "--current-tolerance", "-o", "--csv"}});
}

TEST_F(CliFuzz, SendAddress) {
  // Only what fails before anything is sent: the address and the document.
  fuzz({{"send", "{dir}/timed.json", "--to", "127.0.0.1:9"}, {"--to"}});
}

}  // namespace
}  // namespace aimpath
