// The operation's state and the scope of a step, shared by the files of the operation
// stage (operation.cpp: inputs and reads; operation_plan.cpp; operation_motion.cpp;
// operation_link.cpp). Internal: not installed.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "aimpath/core/error.hpp"
#include "aimpath/operation/operation.hpp"

namespace aimpath::operation {
namespace detail {

// Thrown at a phase boundary when cancel() was called; becomes Status::kCancelled.
struct Cancelled {};

inline Result status_result(Status status, std::string message) {
  Result r;
  r.status = status;
  r.message = std::move(message);
  return r;
}

// Runs body, turning the library's exceptions into a Result: the message is the
// exception's, word for word (the command line prints it as it printed the exception).
template <class Body>
Result guarded(Body&& body) {
  try {
    return body();
  } catch (const Cancelled&) {
    return status_result(Status::kCancelled, "cancelled");
  } catch (const link::ControllerRefused& e) {
    return status_result(Status::kRefused, e.what());
  } catch (const InputError& e) {
    return status_result(Status::kInvalidInput, e.what());
  } catch (const IoError& e) {
    return status_result(Status::kIoError, e.what());
  } catch (const ProcessingError& e) {
    return status_result(Status::kFailed, e.what());
  }
}


}  // namespace detail

// Everything the operation holds. `mutex` guards every member but `step_mutex` (one step
// at a time) and `cancel_requested`. Each derived level has an epoch, increased whenever
// it is discarded or replaced; a step remembers the epoch of the level it will publish and
// publishes only if it is unchanged (else its inputs changed meanwhile: kStale).
struct Operation::State {
  mutable std::mutex mutex;
  std::mutex step_mutex;
  std::atomic<bool> cancel_requested{false};

  // Inputs.
  std::shared_ptr<const Scan> scan;
  SurfaceOptions surface_options;
  std::vector<path::Indication> indications;
  PlanOptions plan_options;
  MotionOptions motion_options;
  ArmSetup arm;
  std::shared_ptr<const arm::ArmModel> arm_model;  // arm.model or the paper's arm

  // Derived.
  std::shared_ptr<const SurfaceModel> surface;
  // The orientation the surface's mesh was prepared for; nullopt for a surface the front
  // end built (never rebuilt here).
  std::optional<path::Orientation> mesh_prepared_for;
  std::shared_ptr<const Plan> plan;
  std::shared_ptr<const Timed> timed;
  std::shared_ptr<const Reach> reach;
  std::shared_ptr<const Joints> joints;
  std::shared_ptr<const Upload> upload;
  bool upload_from_solution = false;  // upload holds solve()'s motion (else a loaded file)
  std::uint64_t upload_joints_epoch = 0;

  std::uint64_t surface_epoch = 0, plan_epoch = 0, timed_epoch = 0, joints_epoch = 0, reach_epoch = 0;

  Progress progress;
  std::function<void(const Progress&)> listener;

  // Invalidation, each with `mutex` held: a level and everything derived from it.
  void drop_surface() {
    surface.reset();
    mesh_prepared_for.reset();
    ++surface_epoch;
    drop_plan();
  }
  void drop_plan() {
    plan.reset();
    ++plan_epoch;
    drop_reach();
    drop_timed();
  }
  void drop_reach() {
    reach.reset();
    ++reach_epoch;
  }
  void drop_timed() {
    timed.reset();
    ++timed_epoch;
    drop_joints();
  }
  void drop_joints() {
    joints.reset();
    ++joints_epoch;
    if (upload_from_solution) upload.reset();
  }

  // What reach() and place() start from, taken under the lock: the plan, a reach with the
  // arm, and the reach epoch (a change of the plan or the arm since makes it stale).
  struct ReachStart {
    std::shared_ptr<const Plan> plan;
    std::shared_ptr<Reach> reach = std::make_shared<Reach>();
    std::optional<collision::Obstacles> collision;  // the arm setup's
    std::shared_ptr<const SurfaceModel> surface;
    std::uint64_t epoch = 0;
  };
  ReachStart reach_start() {
    ReachStart start;
    std::lock_guard lock(mutex);
    start.plan = plan;
    start.reach->model = arm_model;
    start.reach->X_VB = arm.X_VB;
    start.collision = arm.collision;
    start.surface = surface;
    start.epoch = reach_epoch;
    return start;
  }
  // Publishes start's reach unless an input changed since (then kStale, saying `doing`).
  Result publish_reach(ReachStart& start, Result out, const char* doing) {
    std::lock_guard lock(mutex);
    if (reach_epoch != start.epoch)
      return detail::status_result(Status::kStale, std::string("an input changed while ") + doing);
    reach = std::move(start.reach);
    return out;
  }
};

// One step: holds the step mutex, resets the cancel flag, and reports phases.
class Operation::StepScope {
 public:
  StepScope(Operation& op, const char* step) : state_(*op.state_), lock_(state_.step_mutex) {
    state_.cancel_requested = false;
    publish({step, "", 0.0, true});
  }
  ~StepScope() {
    Progress done;
    {
      std::lock_guard lock(state_.mutex);
      done = state_.progress;
    }
    done.running = false;
    publish(done);
  }
  StepScope(const StepScope&) = delete;
  StepScope& operator=(const StepScope&) = delete;

  /// Enters a phase; throws Cancelled when cancel() was called.
  void phase(const char* name, double fraction) {
    if (state_.cancel_requested) throw detail::Cancelled{};
    Progress p;
    {
      std::lock_guard lock(state_.mutex);
      p = state_.progress;
    }
    p.phase = name;
    p.fraction = fraction;
    publish(p);
  }

 private:
  void publish(const Progress& p) {
    std::function<void(const Progress&)> listener;
    {
      std::lock_guard lock(state_.mutex);
      state_.progress = p;
      listener = state_.listener;
    }
    if (listener) listener(p);
  }

  State& state_;
  std::unique_lock<std::mutex> lock_;
};

}  // namespace aimpath::operation
