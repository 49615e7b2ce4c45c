// Embree 3's side of the ray-casting comparison: scene build (default, medium
// quality, device "threads=1"), rtcIntersect1 per ray, rtcIntersect16 packets of 16
// consecutive rays and the stream API (rtcIntersect1M, coherent flag on the camera and
// raster sets), on the same seabed meshes and rays as peers_aimpath. JSON lines on stdout.
//   peers_embree [--max-exp 6] [--repeats 2] [--rays-side 1000]
#include <embree3/rtcore.h>

#include <atomic>
#include <limits>
#include <stdexcept>

#include "tasks.hpp"

namespace {

using namespace aimpath;
using namespace aimpath::bench;
using raycast::Ray;

// Bytes Embree holds (its memory monitor), and their peak.
std::atomic<long long> g_bytes{0}, g_peak{0};
bool monitor(void*, ssize_t bytes, bool) {
  const long long now = g_bytes += bytes;
  long long peak = g_peak.load();
  while (now > peak && !g_peak.compare_exchange_weak(peak, now)) {
  }
  return true;
}

RTCScene build_scene(RTCDevice device, const TriangleMesh& mesh) {
  RTCScene scene = rtcNewScene(device);
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                        3 * sizeof(float), mesh.vertices.size()));
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    for (int k = 0; k < 3; ++k) v[3 * i + k] = static_cast<float>(mesh.vertices[i][k]);
  auto* f = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                           3 * sizeof(unsigned), mesh.faces.size()));
  for (std::size_t i = 0; i < mesh.faces.size(); ++i)
    for (int k = 0; k < 3; ++k) f[3 * i + k] = mesh.faces[i][k];
  rtcCommitGeometry(geom);
  rtcAttachGeometry(scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(scene);
  if (rtcGetDeviceError(device) != RTC_ERROR_NONE) throw std::runtime_error("embree: scene build failed");
  return scene;
}

void set_ray(RTCRayHit& rh, const Ray& ray) {
  rh.ray.org_x = static_cast<float>(ray.origin.x());
  rh.ray.org_y = static_cast<float>(ray.origin.y());
  rh.ray.org_z = static_cast<float>(ray.origin.z());
  rh.ray.dir_x = static_cast<float>(ray.direction.x());
  rh.ray.dir_y = static_cast<float>(ray.direction.y());
  rh.ray.dir_z = static_cast<float>(ray.direction.z());
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = std::numeric_limits<float>::infinity();
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.flags = 0;
  rh.ray.time = 0.0f;
  rh.ray.id = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

std::size_t cast1(RTCScene scene, const std::vector<Ray>& rays) {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  std::size_t hits = 0;
  RTCRayHit rh;
  for (const Ray& ray : rays) {
    set_ray(rh, ray);
    rtcIntersect1(scene, &ctx, &rh);
    hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
  }
  return hits;
}

std::size_t cast16(RTCScene scene, const std::vector<Ray>& rays, bool coherent) {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  if (coherent) ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRayHit16 p;
  alignas(64) int valid[16];
  std::size_t hits = 0;
  for (std::size_t base = 0; base < rays.size(); base += 16) {
    for (int k = 0; k < 16; ++k) {
      const std::size_t i = base + k;
      valid[k] = i < rays.size() ? -1 : 0;
      const Ray& ray = rays[std::min(i, rays.size() - 1)];
      p.ray.org_x[k] = static_cast<float>(ray.origin.x());
      p.ray.org_y[k] = static_cast<float>(ray.origin.y());
      p.ray.org_z[k] = static_cast<float>(ray.origin.z());
      p.ray.dir_x[k] = static_cast<float>(ray.direction.x());
      p.ray.dir_y[k] = static_cast<float>(ray.direction.y());
      p.ray.dir_z[k] = static_cast<float>(ray.direction.z());
      p.ray.tnear[k] = 0.0f;
      p.ray.tfar[k] = std::numeric_limits<float>::infinity();
      p.ray.mask[k] = 0xFFFFFFFFu;
      p.ray.flags[k] = 0;
      p.ray.time[k] = 0.0f;
      p.ray.id[k] = 0;
      p.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      p.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(valid, scene, &ctx, &p);
    for (int k = 0; k < 16; ++k) hits += valid[k] != 0 && p.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
  }
  return hits;
}

// Stream API: rtcIntersect1M over chunks of 256 AoS rays.
std::size_t cast_stream(RTCScene scene, const std::vector<Ray>& rays, bool coherent) {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  if (coherent) ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  constexpr std::size_t kChunk = 256;
  std::vector<RTCRayHit> buf(kChunk);
  std::size_t hits = 0;
  for (std::size_t base = 0; base < rays.size(); base += kChunk) {
    const std::size_t m = std::min(kChunk, rays.size() - base);
    for (std::size_t k = 0; k < m; ++k) set_ray(buf[k], rays[base + k]);
    rtcIntersect1M(scene, &ctx, buf.data(), static_cast<unsigned>(m), sizeof(RTCRayHit));
    for (std::size_t k = 0; k < m; ++k) hits += buf[k].hit.geomID != RTC_INVALID_GEOMETRY_ID;
  }
  return hits;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse_options(argc, argv);
  if (!o.has("raycast")) return 0;
  const std::vector<RaySet> sets = ray_sets(o.rays_side);
  for (const double size : o.sizes()) {
    const TriangleMesh mesh = seabed(seabed_side(size));
    const double tris = static_cast<double>(mesh.faces.size());
    run_isolated("embree " + std::to_string(mesh.faces.size()), [&] {
      std::vector<Record> out;
      // PEERS_EMBREE_CONFIG, e.g. "threads=1,verbose=1" to see the ISA and BVH Embree picks.
      const char* config = std::getenv("PEERS_EMBREE_CONFIG");
      RTCDevice device = rtcNewDevice(config != nullptr ? config : "threads=1");
      if (device == nullptr) throw std::runtime_error("embree: rtcNewDevice failed");
      rtcSetDeviceMemoryMonitorFunction(device, monitor, nullptr);
      RTCScene scene = nullptr;
      const Timing build = best_of(o.repeats, [&] {
        if (scene != nullptr) rtcReleaseScene(scene);
        scene = build_scene(device, mesh);
      });
      Record b{"build", "embree", tris};
      b.timed(build, tris).num("triangles", tris).num("embree_mb", g_bytes.load() / 1e6);
      b.peak_mb = peak_so_far_mb();
      out.push_back(b);
      for (const RaySet& set : sets) {
        const double n = static_cast<double>(set.rays.size());
        const bool coherent = set.task != "rays_random";
        std::size_t hits = 0;
        Timing t = best_of(o.repeats, [&] { hits = cast1(scene, set.rays); });
        out.push_back(Record{set.task, "embree-1", tris});
        out.back().timed(t, n).num("rays", n).num("hits", static_cast<double>(hits));
        t = best_of(o.repeats, [&] { hits = cast16(scene, set.rays, coherent); });
        out.push_back(Record{set.task, "embree-16", tris});
        out.back().timed(t, n).num("rays", n).num("hits", static_cast<double>(hits));
        t = best_of(o.repeats, [&] { hits = cast_stream(scene, set.rays, coherent); });
        out.push_back(Record{set.task, "embree-stream", tris});
        out.back().timed(t, n).num("rays", n).num("hits", static_cast<double>(hits));
      }
      rtcReleaseScene(scene);
      rtcReleaseDevice(device);
      return out;
    });
  }
  return 0;
}
