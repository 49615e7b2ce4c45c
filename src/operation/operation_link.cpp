// Operation's side of the link: the document to send, upload, execute, stop.
#include "aimpath/operation/operation.hpp"

#include <sstream>
#include <utility>

#include "state.hpp"

#include "aimpath/operation/documents.hpp"

namespace aimpath::operation {

using detail::Cancelled;
using detail::guarded;
using detail::status_result;

// ---- The controller ----

Result Operation::load_document(std::vector<std::uint8_t> bytes, const std::string& name) {
  return guarded([&]() -> Result {
    auto upload = std::make_shared<Upload>();
    upload->summary = link::inspect_document(bytes, name);
    upload->name = name;
    upload->bytes = std::move(bytes);
    std::lock_guard lock(state_->mutex);
    state_->upload = std::move(upload);
    state_->upload_from_solution = false;
    return Result{};
  });
}

Result Operation::upload(link::ControllerClient& client, const link::SendOptions& options) {
  StepScope step(*this, "upload");
  return guarded([&]() -> Result {
    std::shared_ptr<const Upload> current;
    std::shared_ptr<const Joints> joints;
    bool from_solution = false;
    std::uint64_t joints_epoch = 0;
    {
      std::lock_guard lock(state_->mutex);
      current = state_->upload;
      from_solution = !current || state_->upload_from_solution;
      joints = state_->joints;
      joints_epoch = state_->joints_epoch;
    }
    auto upload = std::make_shared<Upload>();
    if (from_solution) {
      if (!joints) return status_result(Status::kNotReady, "no joint motion: solve the arm's motion first");
      if (!joints->valid())
        return status_result(Status::kNotReady, "the joint motion is NOT valid: " + joints->issue->message());
      const std::string text = joints_json(*joints);
      upload->name = "joints";
      upload->bytes.assign(text.begin(), text.end());
      upload->summary = link::inspect_document(upload->bytes, upload->name);
    } else {
      *upload = *current;
    }
    step.phase("uploading", 0.0);
    upload->report = client.upload(upload->bytes, options);
    upload->accepted = true;
    std::ostringstream line;
    line << upload->name << " (" << upload->summary.format << ", " << upload->summary.samples << " samples, "
         << upload->bytes.size() << " bytes, crc32 0x" << std::hex << upload->report.document_crc << std::dec
         << ") accepted by " << client.controller().to_string() << " in " << upload->report.chunks << " chunks, "
         << upload->report.retransmissions << " retransmitted";
    Result out;
    out.details.push_back(line.str());
    std::lock_guard lock(state_->mutex);
    if (from_solution && state_->joints_epoch != joints_epoch)
      return status_result(Status::kStale, "the joint motion changed while uploading: upload again");
    state_->upload = std::move(upload);
    state_->upload_from_solution = from_solution;
    state_->upload_joints_epoch = joints_epoch;
    return out;
  });
}

Result Operation::execute(link::ControllerClient& client, const link::ExecuteOptions& options,
                          const std::function<void(const link::StatusPayload&)>& on_status) {
  StepScope step(*this, "execute");
  return guarded([&]() -> Result {
    std::shared_ptr<const Upload> upload;
    {
      std::lock_guard lock(state_->mutex);
      upload = state_->upload;
      if (!upload || !upload->accepted)
        return status_result(Status::kNotReady, "nothing accepted by the controller: upload first");
      if (state_->upload_from_solution && state_->upload_joints_epoch != state_->joints_epoch)
        return status_result(Status::kNotReady, "the uploaded motion is stale: upload again");
    }
    auto record = [&](const link::StatusPayload& s) {
      {
        std::lock_guard lock(state_->mutex);
        auto updated = std::make_shared<Upload>(*state_->upload);
        updated->status = s;
        state_->upload = std::move(updated);
        state_->progress.phase = link::to_string(s.state);
        state_->progress.fraction = s.progress;
      }
      if (on_status) on_status(s);
    };
    const link::ExecutionReport done = client.execute(upload->report.document_crc, options, record);
    std::ostringstream end;
    end << "executed by " << client.controller().to_string() << " in " << done.elapsed_s << " s ("
        << done.heartbeats << " heartbeats); state " << link::to_string(done.final_status.state);
    Result out;
    out.details.push_back(end.str());
    return out;
  });
}

Result Operation::stop(link::ControllerClient& client, const link::SendOptions& options) {
  return guarded([&]() -> Result {
    const link::StatusPayload s = client.command(link::MessageType::kStop, options);
    Result out;
    out.details.push_back("stop: controller " + client.controller().to_string() + " in state " +
                          link::to_string(s.state));
    std::lock_guard lock(state_->mutex);
    if (state_->upload) {
      auto updated = std::make_shared<Upload>(*state_->upload);
      updated->status = s;
      state_->upload = std::move(updated);
    }
    return out;
  });
}

Result Operation::rearm(link::ControllerClient& client, const link::SendOptions& options) {
  return guarded([&]() -> Result {
    const link::StatusPayload s = client.command(link::MessageType::kArm, options);
    const std::string line =
        "rearm: controller " + client.controller().to_string() + " in state " + link::to_string(s.state);
    {
      std::lock_guard lock(state_->mutex);
      if (state_->upload) {
        auto updated = std::make_shared<Upload>(*state_->upload);
        updated->status = s;
        state_->upload = std::move(updated);
      }
    }
    if (s.state == link::ControllerState::kHold) return status_result(Status::kFailed, line + ": still in HOLD");
    Result out;
    out.details.push_back(line);
    return out;
  });
}

}  // namespace aimpath::operation
