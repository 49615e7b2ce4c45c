#include "aimpath/gui/script.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

namespace aimpath::gui {
namespace {

// verb, argument kinds ('n' number, 's' word, 'w' an optional number), description.
struct Verb {
  const char* name;
  const char* args;
  const char* help;
};

constexpr Verb kVerbs[] = {
    {"load", "s", "load FILE            read a cloud or mesh (as aimpath plan --surface)"},
    {"camera", "nnn", "camera X Y Z         the pan/tilt camera's position in V, metres"},
    {"pan_tilt", "nn", "pan_tilt PAN TILT    aim the camera, degrees"},
    {"pan", "n", "pan DEG              turn the camera by DEG"},
    {"tilt", "n", "tilt DEG             tilt the camera by DEG (positive: down)"},
    {"target", "", "target               set a target on the camera's axis (the space bar)"},
    {"undo", "", "undo                 remove the last target"},
    {"clear", "", "clear                remove every target"},
    {"mode", "s", "mode M               auto | flat | transect | template"},
    {"template", "s", "template \"EXPR\"      the template y = f(x)"},
    {"step", "n", "step M               metres between points (0: the mode's default)"},
    {"standoff", "n", "standoff M           hold the tool off the surface, metres"},
    {"orientation", "s", "orientation O        surface | face | smooth"},
    {"speed", "n", "speed V              the tool's speed, m/s"},
    {"bridge_gaps", "s", "bridge_gaps on|off   transect: bridge interruptions"},
    {"plan", "", "plan                 plan the path (waits for it)"},
    {"check", "", "check                reach and arm validation (waits for it)"},
    {"execute", "", "execute              upload and execute (needs VALID and --connect; confirmed)"},
    {"stop", "", "stop                 STOP"},
    {"stop_after", "n", "stop_after SECONDS   STOP SECONDS after the action before began, during its step"},
    {"arm_state", "", "arm_state            report the arm as the controller reports it, against the plan's end"},
    {"wait", "w", "wait [SECONDS]       wait for the running step, then SECONDS more"},
    {"view", "s", "view V               top | side | camera"},
    {"wireframe", "s", "wireframe on|off     the mesh as wireframe"},
    {"template_points", "s", "template_points F.csv the template as x,y points (as plan --template-points)"},
    {"template_length", "n", "template_length M    the template's length (0: |A1A2|)"},
    {"skip_off_surface", "s", "skip_off_surface on|off template: leave out samples off the mesh"},
    {"slow_down", "s", "slow_down on|off     check: time the path under the joint limits (ik --slow-down)"},
    {"arm", "s", "arm URDF|paper       the arm the check solves for (as ik --arm)"},
    {"tool_link", "s", "tool_link LINK       the arm's tool link (as ik --tool-link)"},
    {"mount", "s", "mount \"X Y Z R P Y\"  the arm's base in V, m and degrees (as ik --mount)"},
    {"show_arm", "s", "show_arm on|off      draw the arm (now, and at the planned time)"},
    {"pose_time", "n", "pose_time T          the planned arm at T seconds along the joint motion"},
    {"points", "s", "points reach|accuracy colour the path's points by reach or expected accuracy"},
    {"save_trajectory", "s", "save_trajectory FILE write the plan's TRAJ.json (as aimpath plan -o)"},
    {"screenshot", "s", "screenshot FILE.png  write the window as PNG"},
};

bool parse_number(const std::string& text, double& value) {
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  return ec == std::errc() && ptr == end && std::isfinite(value);
}

std::vector<std::string> split(const std::string& line, const std::string& where) {
  std::vector<std::string> words;
  std::size_t i = 0;
  while (i < line.size()) {
    if (line[i] == ' ' || line[i] == '\t' || line[i] == '\r') {
      ++i;
      continue;
    }
    if (line[i] == '#') break;
    if (line[i] == '"') {
      const std::size_t close = line.find('"', i + 1);
      if (close == std::string::npos) throw ScriptError(where + ": unterminated quote");
      words.push_back(line.substr(i + 1, close - i - 1));
      i = close + 1;
      continue;
    }
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    words.push_back(line.substr(i, j - i));
    i = j;
  }
  return words;
}

}  // namespace

double ScriptAction::number(std::size_t i) const {
  double value = 0.0;
  if (i < args.size()) parse_number(args[i], value);
  return value;
}

Script parse_script(std::string_view text, const std::string& source) {
  Script script;
  script.source = source;
  std::istringstream in{std::string(text)};
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const std::string where = source + ":" + std::to_string(number);
    std::vector<std::string> words = split(line, where);
    if (words.empty()) continue;
    const Verb* verb = nullptr;
    for (const Verb& v : kVerbs)
      if (words[0] == v.name) verb = &v;
    if (!verb) {
      std::string names;
      for (const Verb& v : kVerbs) names += (names.empty() ? "" : ", ") + std::string(v.name);
      throw ScriptError(where + ": unknown action '" + words[0] + "' (expected one of: " + names + ")");
    }
    ScriptAction action;
    action.verb = words[0];
    action.args.assign(words.begin() + 1, words.end());
    action.line = number;
    const std::string kinds = verb->args;
    const std::size_t optional = static_cast<std::size_t>(std::count(kinds.begin(), kinds.end(), 'w'));
    if (action.args.size() > kinds.size() || action.args.size() + optional < kinds.size())
      throw ScriptError(where + ": " + action.verb + " takes " + std::to_string(kinds.size() - optional) +
                        (optional ? "-" + std::to_string(kinds.size()) : std::string()) + " argument(s), found " +
                        std::to_string(action.args.size()) + " (usage: " + verb->help + ")");
    for (std::size_t i = 0; i < action.args.size(); ++i) {
      double value;
      if ((kinds[i] == 'n' || kinds[i] == 'w') && !parse_number(action.args[i], value))
        throw ScriptError(where + ": " + action.verb + ": expected a number, found '" + action.args[i] + "'");
    }
    auto one_of = [&](std::initializer_list<const char*> allowed) {
      for (const char* a : allowed)
        if (action.args[0] == a) return;
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      throw ScriptError(where + ": " + action.verb + ": expected " + list + ", found '" + action.args[0] + "'");
    };
    if (action.verb == "mode") one_of({"auto", "flat", "transect", "template"});
    if (action.verb == "orientation") one_of({"surface", "face", "smooth"});
    if (action.verb == "view") one_of({"top", "side", "camera"});
    if (action.verb == "bridge_gaps" || action.verb == "wireframe" || action.verb == "show_arm" ||
        action.verb == "skip_off_surface" || action.verb == "slow_down")
      one_of({"on", "off"});
    if (action.verb == "points") one_of({"reach", "accuracy"});
    if (action.verb == "wait" && !action.args.empty() && action.number(0) < 0.0)
      throw ScriptError(where + ": wait: expected seconds >= 0, found '" + action.args[0] + "'");
    script.actions.push_back(std::move(action));
  }
  return script;
}

Script read_script(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScriptError(path.string() + ": cannot read the script");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_script(text.str(), path.string());
}

std::string script_verbs() {
  std::string text;
  for (const Verb& v : kVerbs) text += std::string(v.help) + "\n";
  return text;
}

}  // namespace aimpath::gui
