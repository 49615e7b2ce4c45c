#include "aimpath/operation/operation.hpp"

#include <sstream>
#include <utility>

#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/mesh_io.hpp"
#include "state.hpp"

namespace aimpath::operation {

using detail::Cancelled;
using detail::guarded;
using detail::status_result;

const char* to_string(Status status) {
  switch (status) {
    case Status::kOk: return "ok";
    case Status::kInvalidInput: return "invalid input";
    case Status::kIoError: return "i/o error";
    case Status::kFailed: return "failed";
    case Status::kRefused: return "refused";
    case Status::kNotReady: return "not ready";
    case Status::kCancelled: return "cancelled";
    case Status::kStale: return "stale";
  }
  return "?";
}

Operation::Operation() : state_(std::make_unique<State>()) {
  state_->arm_model = std::make_shared<const arm::ArmModel>(arm::paper_arm());
}

Operation::~Operation() = default;

// ---- The scan ----

Result Operation::load_scan(const std::string& path, const io::LoadOptions& options) {
  return guarded([&]() -> Result {
    auto scan = std::make_shared<Scan>();
    scan->source = path;
    if (io::is_mesh_file(path)) {
      io::MeshLoad loaded = io::read_mesh(path, options);
      scan->mesh = std::move(loaded.mesh);
      scan->warnings = std::move(loaded.warnings);
    } else {
      io::CloudLoad loaded = io::read_cloud(path, options);
      scan->cloud = std::move(loaded.cloud);
      scan->warnings = std::move(loaded.warnings);
    }
    set_scan(std::move(*scan));
    return Result{};
  });
}

void Operation::set_scan(Scan scan) {
  auto shared = std::make_shared<const Scan>(std::move(scan));
  std::lock_guard lock(state_->mutex);
  state_->drop_surface();
  state_->scan = std::move(shared);
}

void Operation::set_surface(SurfaceModel surface) {
  auto shared = std::make_shared<const SurfaceModel>(std::move(surface));
  std::lock_guard lock(state_->mutex);
  state_->drop_surface();
  state_->scan.reset();
  state_->surface = std::move(shared);
}

void Operation::set_surface_options(const SurfaceOptions& options) {
  std::lock_guard lock(state_->mutex);
  state_->surface_options = options;
  if (state_->scan) state_->drop_surface();  // a surface the front end built stays
  else state_->drop_plan();
}

// ---- Indications ----

void Operation::add_indication(const path::Indication& indication) {
  std::lock_guard lock(state_->mutex);
  state_->indications.push_back(indication);
  state_->drop_plan();
}

bool Operation::undo_indication() {
  std::lock_guard lock(state_->mutex);
  if (state_->indications.empty()) return false;
  state_->indications.pop_back();
  state_->drop_plan();
  return true;
}

void Operation::clear_indications() {
  std::lock_guard lock(state_->mutex);
  state_->indications.clear();
  state_->drop_plan();
}

void Operation::set_indications(std::vector<path::Indication> indications) {
  std::lock_guard lock(state_->mutex);
  state_->indications = std::move(indications);
  state_->drop_plan();
}

// ---- Progress ----

Progress Operation::progress() const {
  std::lock_guard lock(state_->mutex);
  return state_->progress;
}

void Operation::set_progress_listener(std::function<void(const Progress&)> listener) {
  std::lock_guard lock(state_->mutex);
  state_->listener = std::move(listener);
}

void Operation::cancel() { state_->cancel_requested = true; }

// ---- Reads ----

#define AIMPATH_OPERATION_READ(type, name, member) \
  type Operation::name() const {                   \
    std::lock_guard lock(state_->mutex);           \
    return state_->member;                         \
  }
AIMPATH_OPERATION_READ(std::shared_ptr<const Scan>, scan, scan)
AIMPATH_OPERATION_READ(SurfaceOptions, surface_options, surface_options)
AIMPATH_OPERATION_READ(std::shared_ptr<const SurfaceModel>, surface, surface)
AIMPATH_OPERATION_READ(std::vector<path::Indication>, indications, indications)
AIMPATH_OPERATION_READ(PlanOptions, plan_options, plan_options)
AIMPATH_OPERATION_READ(std::shared_ptr<const Plan>, plan_result, plan)
AIMPATH_OPERATION_READ(MotionOptions, motion_options, motion_options)
AIMPATH_OPERATION_READ(std::shared_ptr<const Timed>, timed, timed)
AIMPATH_OPERATION_READ(ArmSetup, arm_setup, arm)
AIMPATH_OPERATION_READ(std::shared_ptr<const arm::ArmModel>, arm_model, arm_model)
AIMPATH_OPERATION_READ(std::shared_ptr<const Reach>, reach_result, reach)
AIMPATH_OPERATION_READ(std::shared_ptr<const Joints>, joints, joints)
AIMPATH_OPERATION_READ(std::shared_ptr<const Upload>, upload_state, upload)
#undef AIMPATH_OPERATION_READ

}  // namespace aimpath::operation

