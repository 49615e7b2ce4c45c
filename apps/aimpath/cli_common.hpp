// What every `aimpath` command shares: the command registry, exit codes, the mapping of
// exceptions to exit codes, warnings on stderr and small parsing/output helpers.
// The CLI holds no geometry: commands parse arguments, call the stages, print results.
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <functional>
#include <optional>
#include <initializer_list>
#include <iosfwd>
#include <mutex>
#include <thread>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "aimpath/core/types.hpp"
#include "aimpath/operation/operation.hpp"

namespace aimpath::cli {

/// Exit codes, documented in docs/formats.md.
enum ExitCode : int {
  kExitOk = 0,
  kExitInternal = 1,    // a bug: an unexpected exception
  kExitUsage = 2,       // bad or missing argument, CLI11 parse error
  kExitInput = 3,       // an input file's content is invalid (InputError)
  kExitIo = 4,          // a file cannot be read or written (IoError)
  kExitProcessing = 5,  // valid input on which the computation failed (ProcessingError)
  kExitRefused = 6,     // send: the controller answered and refused (docs/protocol.md)
};

/// An argument that parsed but makes no sense (conflicting options, a value CLI11's
/// validators cannot judge). Maps to kExitUsage.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A step of the operation stage that did not succeed: its message and the exit code of
/// its status (exit_code). Thrown by require, mapped by run_guarded.
class StepFailed : public std::runtime_error {
 public:
  StepFailed(const std::string& what, int code) : std::runtime_error(what), code_(code) {}
  int code() const { return code_; }

 private:
  int code_;
};

/// The exit code of a step's status: kInvalidInput 3, kIoError 4, kFailed and kNotReady 5,
/// kRefused 6 (the controller refused), kCancelled and kStale 1 (the command never
/// cancels nor changes an input while a step runs), kOk 0.
int exit_code(operation::Status status);

/// result when it succeeded; else throws StepFailed with its message and exit code.
operation::Result require(operation::Result result);

/// Prints a step's warnings ("aimpath: warning: ...") and then its report lines on stderr.
void print_report(const operation::Result& result);

/// A subcommand and what it does once the command line has parsed. run returns the exit
/// code; it may throw any aimpath::Error (mapped by run_guarded).
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

/// Each cmd_<name>.cpp defines one factory: it adds its subcommand to parent and keeps
/// its option values alive in the returned run closure.
using CommandFactory = Command (*)(CLI::App& parent);

/// Collapses a message to one line (newlines and tabs become spaces, trimmed).
std::string one_line(std::string_view message);

/// Prints "aimpath: <message>" as one line on stderr.
void print_error(std::string_view message);

/// Prints "aimpath: warning: <message>" as one line on stderr.
void warn(std::string_view message);

/// Runs body, mapping exceptions to exit codes with one line on stderr: StepFailed -> its
/// code, UsageError and CLI::ParseError -> 2, InputError -> 3, IoError -> 4, ProcessingError -> 5, anything
/// else (including std::bad_alloc) -> 1. Never lets an exception escape.
int run_guarded(const std::function<int()>& body);

/// CLI11 validator: a finite number > 0 (rejects nan and inf, which CLI11 parses).
const CLI::Validator& positive_finite();
/// CLI11 validator: a finite number >= 0.
const CLI::Validator& non_negative_finite();

/// CLI11 validator for a file to write: a name, not '' (CLI11 takes "-o ''" as given).
const CLI::Validator& output_file();

/// A file a command names: the option (or positional) and the path given; an empty path is
/// an option not given.
struct NamedFile {
  std::string_view option;
  std::string_view path;
};

/// Throws UsageError naming both when an output is one of the inputs (the same file by
/// device and inode, however spelled) or two outputs are the same file: nothing the user
/// gave is overwritten by the command that reads it. Call before anything is read.
void check_outputs(std::initializer_list<NamedFile> inputs, std::initializer_list<NamedFile> outputs);

/// Flushes stdout (C++ and C streams); false if anything written there was lost.
bool flush_stdout();

/// Parses "x,y,z" (three finite numbers, commas and/or spaces). Throws UsageError naming
/// option on anything else.
Vec3 parse_vec3(std::string_view text, std::string_view option);

/// Parses "K,STD" for statistical outlier removal: K an integer >= 1, STD finite > 0.
/// Throws UsageError naming option otherwise.
std::pair<std::size_t, double> parse_outlier_spec(std::string_view text, std::string_view option);

/// The --help text of --transform.
inline constexpr const char* kTransformHelp =
    "Frame of the file, its pose X_VS in the vehicle frame: identity | ned | frd | optical (camera optical "
    "frame, REP-103: z forward, x right, y down) | \"x y z roll pitch yaw\" (m, deg; as --mount) | 16 numbers "
    "(row-major 4x4)";

/// The --transform value (a name, 6 or 16 numbers: io::parse_load_transform) as X_VS; a bad value is a
/// usage error (UsageError naming --transform), not an input-file error.
Iso3 parse_transform_option(std::string_view text);

/// The --help text of --level.
inline constexpr const char* kLevelHelp =
    "Level the scan: after --transform, rotate it about the vehicle origin so that its fitted plane's normal "
    "(on the sensor's side) is +z";

/// X_VS for a scan file: --transform (empty: identity) and, with level, then the rotation
/// that levels the scan so transformed (surface::level_transform of its RANSAC plane; the
/// file is read once for it). Empty when neither is given. A bad --transform is a
/// UsageError; the file's errors and the plane fit's propagate.
std::optional<Iso3> scan_transform(const std::string& transform, bool level, const std::string& scan_path);

/// A vector as a JSON array [x, y, z].
nlohmann::json to_json(const Vec3& v);

/// Writes json to out, pretty-printed (indent 2), followed by a newline.
void print_json(std::ostream& out, const nlohmann::json& json);

/// Writes every (file, text) or none (write_files_atomic), skipping empty file names: a
/// failure leaves every existing file as it was. Throws IoError.
void write_all(const std::vector<std::pair<std::string, std::string>>& outputs);

/// One line "wrote FILE" on stderr per (file, text) of outputs with a file name.
void print_written(const std::vector<std::pair<std::string, std::string>>& outputs);

/// Adds `--quiet,-q` (no progress on stderr) to a subcommand; quiet() is then true when it
/// was given, or when the environment has AIMPATH_QUIET set to anything but "" or "0".
void add_quiet_flag(CLI::App& command);
bool quiet();

/// Progress on stderr for steps longer than about a second (kShowAfter, or the environment's
/// AIMPATH_PROGRESS_AFTER_MS, milliseconds, e.g. 0 to show every step): on a terminal
/// (isatty) one bar redrawn in place and cleared when the step ends; otherwise one plain
/// line per phase, "aimpath: plan: meshing the scan (15 %, 1.2 s)", and "aimpath: plan:
/// done in 3.4 s". Nothing with quiet(). It shows operation::Progress as the operation
/// stage reports it (attach it with Operation::set_progress_listener(printer.listener()),
/// or call update() for a stage run directly); the printer outlives the steps it shows.
class ProgressPrinter {
 public:
  static constexpr std::chrono::milliseconds kShowAfter{1000};
  ProgressPrinter();
  /// Attaches to op's progress.
  explicit ProgressPrinter(operation::Operation& op);
  ~ProgressPrinter();
  ProgressPrinter(const ProgressPrinter&) = delete;
  ProgressPrinter& operator=(const ProgressPrinter&) = delete;

  /// Where the step is now (thread-safe).
  void update(const operation::Progress& progress);
  std::function<void(const operation::Progress&)> listener();

 private:
  void loop();
  void draw_locked(bool final);

  const bool enabled_;
  const bool terminal_;
  std::chrono::milliseconds show_after_ = kShowAfter;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  operation::Progress progress_;
  std::chrono::steady_clock::time_point step_start_{};
  std::string shown_phase_;  // the phase a plain line was last printed for
  bool shown_ = false;       // this step has been shown
  bool bar_drawn_ = false;   // a bar is on the terminal's line
  std::thread thread_;
};

/// Writes json to path atomically (indent 2, trailing newline). Throws IoError.
void write_json_file(const std::string& path, const nlohmann::json& json);

}  // namespace aimpath::cli
