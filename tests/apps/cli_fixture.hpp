// What the end-to-end tests of the `aimpath` command share: a fresh folder per test, the
// built binary run with stdout and stderr to files (no pipe to fill) and killed after a
// timeout (every wait bounded), and the one-line error contract. AIMPATH_CLI is the
// binary's path (tests/apps/CMakeLists.txt). Commands run with AIMPATH_QUIET=1: a step
// over the progress printer's threshold (a second) would otherwise add progress lines to
// stderr, so what a test reads would depend on the machine's speed (the sanitizers' build,
// a loaded host); a test of the progress lines unsets it.
#pragma once

#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace aimpath::testing_cli {

namespace fs = std::filesystem;

// A command that has not finished after this long is killed and the test fails; the
// slowest one (demo) takes well under a second in Release.
inline constexpr auto kTimeout = std::chrono::seconds(120);

struct Outcome {
  int exit_code = -1;
  std::string out;
  std::string err;
};

inline std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void spit(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

class CliFixture : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("aimpath_" + std::string(info->test_suite_name()) + "_" +
                                        std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    ::setenv("AIMPATH_QUIET", "1", 1);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  struct Process {
    pid_t pid = -1;
    fs::path out, err;
  };
  // Starts the aimpath binary with args; stdout and stderr go to files named after tag.
  // stdout_to, when given, replaces the stdout file (e.g. /dev/full).
  Process start(const std::vector<std::string>& args, const std::string& tag = "run",
                const char* stdout_to = nullptr) {
    Process p{-1, dir_ / ("." + tag + ".stdout"), dir_ / ("." + tag + ".stderr")};
    if (stdout_to) p.out = stdout_to;
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, p.out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, p.err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<std::string> storage{AIMPATH_CLI};
    storage.insert(storage.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& s : storage) argv.push_back(s.data());
    argv.push_back(nullptr);
    if (posix_spawn(&p.pid, AIMPATH_CLI, &actions, nullptr, argv.data(), environ) != 0) {
      ADD_FAILURE() << "cannot start " << AIMPATH_CLI;
      p.pid = -1;
    }
    posix_spawn_file_actions_destroy(&actions);
    return p;
  }
  // Waits for p (killing it after kTimeout) and collects its exit code and output.
  Outcome wait(const Process& p) {
    Outcome result;
    if (p.pid < 0) return result;
    int status = 0;
    const auto deadline = std::chrono::steady_clock::now() + kTimeout;
    while (::waitpid(p.pid, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() > deadline) {
        ::kill(p.pid, SIGKILL);
        ::waitpid(p.pid, &status, 0);
        ADD_FAILURE() << "timed out";
        return result;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    const bool own_stdout = p.out.parent_path() == dir_;
    result.out = own_stdout ? slurp(p.out) : std::string();
    result.err = slurp(p.err);
    if (own_stdout) fs::remove(p.out);
    fs::remove(p.err);
    return result;
  }
  Outcome run(const std::vector<std::string>& args) { return wait(start(args)); }

  // The error contract: the exit code, nothing on stdout, exactly one line on stderr
  // starting "aimpath: " and containing `mention`.
  void expect_error(const Outcome& r, int code, const std::string& mention) {
    EXPECT_EQ(r.exit_code, code) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_EQ(r.err.rfind("aimpath: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(mention), std::string::npos) << "expected '" << mention << "' in: " << r.err;
  }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // Every file in the test folder (the atomic writer's temporaries would show here).
  std::vector<std::string> listing() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }

  fs::path dir_;
};

}  // namespace aimpath::testing_cli
