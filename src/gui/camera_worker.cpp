#include "aimpath/gui/camera_worker.hpp"

#include <algorithm>
#include <utility>

namespace aimpath::gui {

CameraImage render_request(const CameraRequest& request, int threads) {
  const SceneMesh* scene = request.scene.get();
  if (scene && scene->bvh && scene->mesh.num_faces() > 0)
    return render_camera(*scene->bvh, scene->mesh, request.pose, request.intrinsics, scene->bounds.min().z(),
                         scene->bounds.max().z(), threads);
  CameraImage image;
  image.width = request.intrinsics.width;
  image.height = request.intrinsics.height;
  image.rgb.resize(3 * static_cast<std::size_t>(image.width) * image.height);
  for (std::size_t i = 0; i < image.rgb.size(); i += 3) std::copy(kWaterRgb, kWaterRgb + 3, &image.rgb[i]);
  return image;
}

CameraWorker::CameraWorker(int threads) : threads_(threads), thread_([this] { loop(); }) {}

CameraWorker::~CameraWorker() {
  {
    std::lock_guard lock(mutex_);
    quit_ = true;
    pending_.reset();
  }
  cv_.notify_all();
  thread_.join();
}

std::uint64_t CameraWorker::request(CameraRequest request) {
  std::uint64_t id;
  {
    std::lock_guard lock(mutex_);
    id = ++next_id_;
    pending_ = std::move(request);
    pending_id_ = id;
  }
  cv_.notify_all();
  return id;
}

void CameraWorker::loop() {
  for (;;) {
    CameraRequest request;
    std::uint64_t id;
    {
      std::unique_lock lock(mutex_);
      cv_.wait(lock, [this] { return quit_ || pending_.has_value(); });
      if (quit_) return;
      request = std::move(*pending_);
      pending_.reset();
      id = pending_id_;
      rendering_ = true;
    }
    auto frame = std::make_shared<CameraFrame>();
    if (request.source) {
      auto [image, shown] = request.source(request.pose, request.intrinsics);
      frame->image = std::move(image);
      request.pose = shown;
    } else {
      frame->image = render_request(request, threads_);
    }
    frame->request = std::move(request);
    frame->id = id;
    {
      std::lock_guard lock(mutex_);
      latest_ = std::move(frame);
      ++renders_;
      rendering_ = false;
    }
    cv_.notify_all();
  }
}

std::optional<CameraFrame> CameraWorker::take_newer(std::uint64_t& seen) const {
  std::shared_ptr<const CameraFrame> frame;
  {
    std::lock_guard lock(mutex_);
    frame = latest_;
  }
  if (!frame || frame->id <= seen) return std::nullopt;
  seen = frame->id;
  return *frame;
}

bool CameraWorker::idle() const {
  std::lock_guard lock(mutex_);
  return !rendering_ && !pending_;
}

void CameraWorker::wait_idle() const {
  std::unique_lock lock(mutex_);
  cv_.wait(lock, [this] { return quit_ || (!rendering_ && !pending_); });
}

std::uint64_t CameraWorker::renders() const {
  std::lock_guard lock(mutex_);
  return renders_;
}

}  // namespace aimpath::gui
