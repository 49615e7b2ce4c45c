// The console's frame time with a 1M-triangle scan, as the operator sees it: `aimpath
// console` in a 1280 × 800 window under Xvfb with Mesa's software renderer (llvmpipe),
// scripted to load the scan, set targets, plan and check (so the path, the targets, the
// tool frames and the arm are drawn), then to orbit-draw for a few seconds with
// --frame-stats (every frame drawn anew, as while orbiting). It reports the console's own
// frame-stats line: wall and CPU time per frame (mean, median, p95, max) of the frames in
// which no step ran, and the triangles drawn. Run at the default level of detail and with
// the whole scan drawn, to show where the time goes.
// usage: bench_console_frame [SECONDS]   (default 4 s of drawing per run)
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include <unistd.h>

#include "aimpath/io/mesh_io.hpp"

namespace {

// A rippled seabed 1.45 m below the vehicle with a pipe-like ridge across it, 1.2 × 1.2 m
// ahead of the camera: (n+1)² vertices, 2n² triangles.
aimpath::TriangleMesh seabed(int n) {
  aimpath::TriangleMesh mesh;
  mesh.vertices.reserve(static_cast<std::size_t>(n + 1) * (n + 1));
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = 0.4 + 1.2 * i / n, y = -0.6 + 1.2 * j / n;
      const double ridge = 0.08 * std::exp(-std::pow((x - 1.0) / 0.06, 2));
      mesh.vertices.emplace_back(x, y, -1.45 + 0.01 * std::sin(40.0 * x) * std::cos(30.0 * y) + ridge);
    }
  mesh.faces.reserve(2 * static_cast<std::size_t>(n) * n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const std::uint32_t a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      mesh.faces.push_back({a, b, d});
      mesh.faces.push_back({a, d, c});
    }
  return mesh;
}

std::string run(const std::string& command) {
  std::string out;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) return out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe)) out += buf;
  ::pclose(pipe);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 4.0;
  if (std::system("command -v xvfb-run > /dev/null 2>&1") != 0) {
    std::cout << "bench_console_frame: skipped (no xvfb-run)\n";
    return 0;
  }
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("aimpath_bench_console_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const aimpath::TriangleMesh mesh = seabed(708);  // 1,002,528 triangles
  aimpath::io::write_ply(dir / "scan.ply", mesh);
  {
    std::ofstream script(dir / "frames.txt");
    script << "load " << (dir / "scan.ply").string() << "\n"
           << "camera 0.3 0.0 -0.3\n"
           << "pan_tilt 20 65\ntarget\npan_tilt -20 65\ntarget\n"
           << "mode transect\nplan\ncheck\npose_time 1\nview side\n"
           << "wait " << seconds << "\n";
  }
  std::cout << "console frame time, 1280x800, Xvfb + Mesa llvmpipe, scan of " << mesh.num_faces()
            << " triangles; the host is shared with other builds: CPU time per frame is the figure, wall time "
               "depends on the load\n";
  for (const char* lod : {"100000", "2000000"}) {
    const std::string command = "cd " + dir.string() +
                                " && LIBGL_ALWAYS_SOFTWARE=1 xvfb-run -a -s '-screen 0 1280x800x24' " AIMPATH_EXE
                                " console --script frames.txt --screenshot shot.png --frame-stats"
                                " --max-display-triangles " +
                                std::string(lod) + " 2>&1";
    const std::string out = run(command);
    std::string line;
    for (std::size_t at = out.find("frame time:"); at != std::string::npos;) {
      line = out.substr(at, out.find('\n', at) - at);
      break;
    }
    std::cout << "--max-display-triangles " << lod << ": " << (line.empty() ? "no frame stats:\n" + out : line)
              << "\n";
  }
  std::filesystem::remove_all(dir);
  return 0;
}
