// Test helper shared by the link tests: a reference controller serving on an ephemeral
// loopback port on its own thread, for at most 20 s.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <thread>
#include <utility>

#include "aimpath/link/controller.hpp"
#include "aimpath/link/udp_socket.hpp"

namespace aimpath::link::test_support {

class ControllerThread {
 public:
  /// setup (optional) sees the controller before it serves (e.g. its joint state).
  explicit ControllerThread(ControllerOptions options = {}, const std::function<void(Controller&)>& setup = {})
      : socket_(0, "127.0.0.1"), controller_(std::move(options)) {
    if (setup) setup(controller_);
    thread_ = std::thread(
        [this] { controller_.serve(socket_, std::chrono::seconds(20), [this] { return stop_.load(); }); });
  }
  ~ControllerThread() { stop(); }
  ControllerThread(const ControllerThread&) = delete;
  ControllerThread& operator=(const ControllerThread&) = delete;

  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  Endpoint endpoint() const { return loopback(socket_.local_port()); }
  const Controller& controller() const { return controller_; }  // read only after stop()

 private:
  UdpSocket socket_;
  Controller controller_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace aimpath::link::test_support
