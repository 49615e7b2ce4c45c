#include "cli_common.hpp"

#include <unistd.h>

#include <cmath>
#include <charconv>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <system_error>
#include <iostream>
#include <new>
#include <ostream>

#include "aimpath/core/atomic_file.hpp"
#include "aimpath/core/error.hpp"
#include "aimpath/core/quote.hpp"
#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/load_transform.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "aimpath/surface/level.hpp"

namespace aimpath::cli {
namespace {

// Splits on commas and whitespace; empty fields between two commas are kept as empty
// tokens so that "1,,2" is rejected rather than read as two numbers.
std::vector<std::string> split_list(std::string_view text) {
  std::vector<std::string> tokens;
  std::string current;
  bool pending = false;
  for (char c : text) {
    if (c == ',') {
      tokens.push_back(current);
      current.clear();
      pending = true;
    } else if (c == ' ' || c == '\t') {
      if (!current.empty()) {
        tokens.push_back(current);
        current.clear();
        pending = false;
      }
    } else {
      current += c;
      pending = true;
    }
  }
  if (pending || !current.empty()) tokens.push_back(current);
  return tokens;
}

bool parse_double(const std::string& token, double& value) {
  if (token.empty()) return false;
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, value);
  return ec == std::errc() && ptr == end && std::isfinite(value);
}

}  // namespace

std::string one_line(std::string_view message) {
  std::string out;
  out.reserve(message.size());
  for (char c : message) {
    const bool space = c == '\n' || c == '\r' || c == '\t';
    if (space) {
      if (!out.empty() && out.back() != ' ') out += ' ';
    } else {
      out += c;
    }
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

namespace {

// A message as it reaches the terminal: one line, printable, and cut if it is long (what
// it quotes was cut by quote(); this is the last defence for text that was not).
std::string terminal_line(std::string_view message) {
  constexpr std::size_t kMaxMessageBytes = 2000;
  std::string line = printable(one_line(message));
  if (line.size() > kMaxMessageBytes) line = line.substr(0, kMaxMessageBytes) + "... (cut)";
  return line;
}

}  // namespace

void print_error(std::string_view message) {
  std::cerr << "aimpath: " << terminal_line(message) << std::endl;
}

void warn(std::string_view message) {
  std::cerr << "aimpath: warning: " << terminal_line(message) << std::endl;
}

const CLI::Validator& output_file() {
  static const CLI::Validator validator(
      [](std::string& text) -> std::string {
        if (text.empty()) return "expected a file name to write, got ''";
        return {};
      },
      "FILE", "output_file");
  return validator;
}

void check_outputs(std::initializer_list<NamedFile> inputs, std::initializer_list<NamedFile> outputs) {
  namespace fs = std::filesystem;
  const auto same = [](std::string_view a, std::string_view b) {
    std::error_code ec;
    if (fs::equivalent(fs::path(a), fs::path(b), ec) && !ec) return true;
    // Files not there yet: the same name once resolved.
    const fs::path ca = fs::weakly_canonical(fs::path(a), ec);
    if (ec) return false;
    const fs::path cb = fs::weakly_canonical(fs::path(b), ec);
    return !ec && ca == cb;
  };
  const auto named = [](const NamedFile& f) { return std::string(f.option) + " " + quote(f.path, 200); };
  for (auto out = outputs.begin(); out != outputs.end(); ++out) {
    if (out->path.empty()) continue;
    for (const NamedFile& in : inputs)
      if (!in.path.empty() && same(in.path, out->path))
        throw UsageError(named(*out) + " is the input " + named(in) + ": write the output to another file");
    for (auto other = outputs.begin(); other != out; ++other)
      if (!other->path.empty() && same(other->path, out->path))
        throw UsageError(named(*out) + " is the same file as " + named(*other));
  }
}

bool flush_stdout() {
  std::cout.flush();
  const bool cpp_ok = !std::cout.fail();
  const bool c_ok = std::fflush(stdout) == 0 && !std::ferror(stdout);
  return cpp_ok && c_ok;
}

int exit_code(operation::Status status) {
  switch (status) {
    case operation::Status::kOk: return kExitOk;
    case operation::Status::kInvalidInput: return kExitInput;
    case operation::Status::kIoError: return kExitIo;
    case operation::Status::kFailed:
    case operation::Status::kNotReady: return kExitProcessing;
    case operation::Status::kRefused: return kExitRefused;
    case operation::Status::kCancelled:
    case operation::Status::kStale: return kExitInternal;
  }
  return kExitInternal;
}

operation::Result require(operation::Result result) {
  if (!result.ok()) throw StepFailed(result.message, exit_code(result.status));
  return result;
}

void print_report(const operation::Result& result) {
  for (const auto& w : result.warnings) warn(w);
  for (const auto& line : result.details) std::cerr << line << '\n';
}

int run_guarded(const std::function<int()>& body) {
  try {
    return body();
  } catch (const StepFailed& e) {
    print_error(e.what());
    return e.code();
  } catch (const UsageError& e) {
    print_error(e.what());
    return kExitUsage;
  } catch (const CLI::ParseError& e) {
    print_error(std::string(e.what()) + " (see --help)");
    return kExitUsage;
  } catch (const InputError& e) {
    print_error(e.what());
    return kExitInput;
  } catch (const IoError& e) {
    print_error(e.what());
    return kExitIo;
  } catch (const ProcessingError& e) {
    print_error(e.what());
    return kExitProcessing;
  } catch (const std::bad_alloc&) {
    print_error("internal error: out of memory");
    return kExitInternal;
  } catch (const std::exception& e) {
    print_error(std::string("internal error: ") + e.what());
    return kExitInternal;
  } catch (...) {
    print_error("internal error: unknown exception");
    return kExitInternal;
  }
}

const CLI::Validator& positive_finite() {
  static const CLI::Validator validator(
      [](std::string& text) -> std::string {
        double value = 0.0;
        if (!parse_double(text, value) || !(value > 0.0))
          return "expected a finite number > 0, got '" + text + "'";
        return {};
      },
      "NUMBER > 0", "positive_finite");
  return validator;
}

const CLI::Validator& non_negative_finite() {
  static const CLI::Validator validator(
      [](std::string& text) -> std::string {
        double value = 0.0;
        if (!parse_double(text, value) || !(value >= 0.0))
          return "expected a finite number >= 0, got '" + text + "'";
        return {};
      },
      "NUMBER >= 0", "non_negative_finite");
  return validator;
}

Vec3 parse_vec3(std::string_view text, std::string_view option) {
  const auto tokens = split_list(text);
  Vec3 v;
  if (tokens.size() != 3)
    throw UsageError(std::string(option) + ": expected x,y,z (3 numbers), got '" +
                     std::string(text) + "'");
  for (int i = 0; i < 3; ++i) {
    if (!parse_double(tokens[static_cast<std::size_t>(i)], v[i]))
      throw UsageError(std::string(option) + ": '" + tokens[static_cast<std::size_t>(i)] +
                       "' is not a finite number");
  }
  return v;
}

std::pair<std::size_t, double> parse_outlier_spec(std::string_view text, std::string_view option) {
  const auto tokens = split_list(text);
  const std::string expected = std::string(option) + ": expected K,STD (K neighbours >= 1, STD > 0), got '" +
                               std::string(text) + "'";
  if (tokens.size() != 2) throw UsageError(expected);
  std::size_t k = 0;
  const std::string& kt = tokens[0];
  const auto [ptr, ec] = std::from_chars(kt.data(), kt.data() + kt.size(), k);
  if (kt.empty() || ec != std::errc() || ptr != kt.data() + kt.size() || k < 1)
    throw UsageError(expected);
  double std_ratio = 0.0;
  if (!parse_double(tokens[1], std_ratio) || !(std_ratio > 0.0)) throw UsageError(expected);
  return {k, std_ratio};
}

Iso3 parse_transform_option(std::string_view text) {
  try {
    return io::parse_load_transform(text, "--transform");
  } catch (const InputError& e) {
    throw UsageError(e.what());
  }
}

std::optional<Iso3> scan_transform(const std::string& transform, bool level, const std::string& scan_path) {
  std::optional<Iso3> X_VS;
  if (!transform.empty()) X_VS = parse_transform_option(transform);
  if (!level) return X_VS;
  io::LoadOptions load;
  load.X_VS = X_VS;
  PointCloud cloud;
  if (io::is_mesh_file(scan_path)) {
    cloud.points = io::read_mesh(scan_path, load).mesh.vertices;
    cloud.width = cloud.points.size();
    cloud.sensor_V = X_VS ? Vec3(X_VS->translation()) : Vec3::Zero();
  } else {
    cloud = io::read_cloud(scan_path, load).cloud;
  }
  const Iso3 L = surface::level_transform(cloud);
  return X_VS ? L * *X_VS : L;
}

nlohmann::json to_json(const Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

void print_json(std::ostream& out, const nlohmann::json& json) {
  out << json.dump(2) << '\n';
  out.flush();
}

void write_json_file(const std::string& path, const nlohmann::json& json) {
  write_file_atomic(
      path, [&](std::ostream& out) { out << json.dump(2) << '\n'; }, /*binary=*/false);
}

void write_all(const std::vector<std::pair<std::string, std::string>>& outputs) {
  std::vector<AtomicOutput> files;
  for (const auto& [file, text] : outputs)
    if (!file.empty()) files.push_back({file, [&text = text](std::ostream& out) { out << text; }});
  write_files_atomic(files);
}

void print_written(const std::vector<std::pair<std::string, std::string>>& outputs) {
  for (const auto& [file, text] : outputs)
    if (!file.empty()) std::cerr << "wrote " << file << '\n';
}

// ---- Progress ----

namespace {
bool quiet_flag = false;
}  // namespace

void add_quiet_flag(CLI::App& command) {
  command.add_flag("--quiet,-q", quiet_flag, "No progress on stderr (also: AIMPATH_QUIET=1)");
}

bool quiet() {
  const char* env = std::getenv("AIMPATH_QUIET");
  return quiet_flag || (env != nullptr && *env != '\0' && std::string_view(env) != "0");
}

ProgressPrinter::ProgressPrinter() : enabled_(!quiet()), terminal_(isatty(STDERR_FILENO) == 1) {
  if (const char* after = std::getenv("AIMPATH_PROGRESS_AFTER_MS")) {
    char* end = nullptr;
    const long ms = std::strtol(after, &end, 10);
    if (end != after && *end == '\0' && ms >= 0) show_after_ = std::chrono::milliseconds(ms);
  }
  if (enabled_) thread_ = std::thread([this] { loop(); });
}

ProgressPrinter::ProgressPrinter(operation::Operation& op) : ProgressPrinter() {
  op.set_progress_listener(listener());
}

ProgressPrinter::~ProgressPrinter() {
  if (!thread_.joinable()) return;
  {
    // a step cut short (an error on its way out): its bar goes, no "done" line
    std::lock_guard lock(mutex_);
    stop_ = true;
    if (bar_drawn_) {
      std::fputs("\r\033[K", stderr);
      std::fflush(stderr);
      bar_drawn_ = false;
    }
  }
  wake_.notify_all();
  thread_.join();
}

std::function<void(const operation::Progress&)> ProgressPrinter::listener() {
  return [this](const operation::Progress& p) { update(p); };
}

void ProgressPrinter::update(const operation::Progress& p) {
  if (!enabled_) return;
  std::lock_guard lock(mutex_);
  const bool starts = p.running && (!progress_.running || p.step != progress_.step);
  if (starts) {
    step_start_ = std::chrono::steady_clock::now();
    shown_ = false;
    shown_phase_.clear();
  }
  const bool ends = progress_.running && !p.running;
  progress_ = p;
  const bool due = p.running && std::chrono::steady_clock::now() - step_start_ >= show_after_;
  if (shown_ ? (ends || p.phase != shown_phase_) : due) draw_locked(ends);
  if (ends) shown_ = false;
}

void ProgressPrinter::loop() {
  std::unique_lock lock(mutex_);
  while (!stop_) {
    wake_.wait_for(lock, std::chrono::milliseconds(terminal_ ? 100 : 200));
    if (stop_ || !progress_.running) continue;
    if (std::chrono::steady_clock::now() - step_start_ < show_after_) continue;
    if (!shown_ || terminal_) draw_locked(false);
  }
}

// Draws the bar (terminal) or prints the phase's line (plain). final: the step ended.
void ProgressPrinter::draw_locked(bool final) {
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - step_start_).count();
  const std::string name = progress_.step.empty() ? "working" : progress_.step;
  char line[256];
  if (terminal_) {
    if (final) {
      if (bar_drawn_) std::fputs("\r\033[K", stderr);
      bar_drawn_ = false;
    } else {
      constexpr int kWidth = 24;
      const int filled = static_cast<int>(std::clamp(progress_.fraction, 0.0, 1.0) * kWidth);
      std::string bar(static_cast<std::size_t>(filled), '=');
      bar.resize(kWidth, ' ');
      std::snprintf(line, sizeof line, "\r\033[Kaimpath: %s [%s] %3.0f %% %.1f s %s", name.c_str(), bar.c_str(),
                    100.0 * progress_.fraction, elapsed, progress_.phase.c_str());
      std::fputs(line, stderr);
      bar_drawn_ = true;
    }
  } else if (final) {
    std::snprintf(line, sizeof line, "aimpath: %s: done in %.1f s\n", name.c_str(), elapsed);
    std::fputs(line, stderr);
  } else {
    std::snprintf(line, sizeof line, "aimpath: %s: %s (%.0f %%, %.1f s)\n", name.c_str(),
                  progress_.phase.empty() ? "working" : progress_.phase.c_str(), 100.0 * progress_.fraction, elapsed);
    std::fputs(line, stderr);
  }
  std::fflush(stderr);
  shown_ = true;
  shown_phase_ = progress_.phase;
}

}  // namespace aimpath::cli
