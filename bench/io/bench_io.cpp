// Reader and writer throughput: a real organized binary_compressed PCD (640x480), and
// binary / ascii PLY of generated clouds and meshes. Files go to /dev/shm when it exists,
// so the figures are parsing speed, not disk speed.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <random>

#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/mesh_io.hpp"

namespace {

using namespace aimpath;

std::filesystem::path scratch(const std::string& name) {
  std::error_code ec;
  const auto base = std::filesystem::is_directory("/dev/shm", ec) ? std::filesystem::path("/dev/shm")
                                                                   : std::filesystem::temp_directory_path();
  return base / ("aimpath_bench_io_" + name);
}

PointCloud random_cloud(std::size_t n) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-20, 20);
  PointCloud c;
  c.points.resize(n);
  for (auto& p : c.points) p = Vec3(u(rng), u(rng), u(rng));
  c.width = n;
  return c;
}

// A w x w grid, two triangles per cell.
TriangleMesh grid_mesh(std::uint32_t w) {
  TriangleMesh m;
  for (std::uint32_t i = 0; i < w; ++i)
    for (std::uint32_t j = 0; j < w; ++j) m.vertices.emplace_back(i, j, 0.1 * std::sin(i + j));
  for (std::uint32_t i = 0; i + 1 < w; ++i)
    for (std::uint32_t j = 0; j + 1 < w; ++j) {
      const std::uint32_t a = i * w + j;
      m.faces.push_back({a, a + w, a + 1});
      m.faces.push_back({a + 1, a + w, a + w + 1});
    }
  return m;
}

void BM_ReadRealCompressedPcd(benchmark::State& state) {
  const std::filesystem::path path = std::filesystem::path(AIMPATH_REAL_DATA) / "table_scene_mug_stereo_textured.pcd";
  for (auto _ : state) benchmark::DoNotOptimize(io::read_cloud(path).cloud.points.data());
  state.SetItemsProcessed(state.iterations() * 640 * 480);
}
BENCHMARK(BM_ReadRealCompressedPcd)->Unit(benchmark::kMillisecond);

void BM_CloudPly(benchmark::State& state, io::PlyEncoding enc, bool write) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const PointCloud cloud = random_cloud(n);
  const auto path = scratch("cloud.ply");
  io::write_ply(path, cloud, enc);
  for (auto _ : state) {
    if (write) io::write_ply(path, cloud, enc);
    else benchmark::DoNotOptimize(io::read_cloud(path).cloud.points.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
  std::filesystem::remove(path);
}
BENCHMARK_CAPTURE(BM_CloudPly, read_binary, io::PlyEncoding::kBinaryLittleEndian, false)
    ->Arg(1'000'000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CloudPly, write_binary, io::PlyEncoding::kBinaryLittleEndian, true)
    ->Arg(1'000'000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CloudPly, read_ascii, io::PlyEncoding::kAscii, false)->Arg(1'000'000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CloudPly, write_ascii, io::PlyEncoding::kAscii, true)->Arg(1'000'000)->Unit(benchmark::kMillisecond);

void BM_ReadMeshPly(benchmark::State& state) {
  const TriangleMesh mesh = grid_mesh(static_cast<std::uint32_t>(state.range(0)));
  const auto path = scratch("mesh.ply");
  io::write_ply(path, mesh);
  for (auto _ : state) benchmark::DoNotOptimize(io::read_mesh(path).mesh.faces.data());
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(mesh.num_faces()));
  std::filesystem::remove(path);
}
BENCHMARK(BM_ReadMeshPly)->Arg(708)->Unit(benchmark::kMillisecond);  // ~1M faces

}  // namespace
