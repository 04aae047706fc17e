// in_process_server.hpp - hgpd's serving path without LCM: intake -> queue -> worker ->
// a capturing sink, on a synthetic model saved to a temporary file. Requests are served on
// the calling thread; with workers > 1 the extra workers are batch helpers the test runs.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "clock.hpp"
#include "daemon_test_support.hpp"
#include "request_intake.hpp"
#include "worker.hpp"

namespace hgpd_test {

struct InProcessServer {
  explicit InProcessServer(const hgp::ModelSpec& spec, int max_horizon = 30, int mc_samples = 64,
                           int workers = 1)
      : file("served_" + spec.name + ".hgp") {
    REQUIRE(save(spec, file.path));
    limits.max_horizon = max_horizon;
    limits.max_components = 4;
    limits.mc_samples = mc_samples;
    limits.workers = workers;
    std::string error;
    auto model = hgpd::ServingModel::load(file.path, limits, &error);
    INFO(error);
    REQUIRE(model);
    holder.set(model);
    queue.reset(new hgpd::RequestQueue(4, hgpd::max_queued_request_bytes(model->request_limits())));
    hgpd::WorkerOptions options;
    options.min_mc_samples = 8;
    options.batch_helpers = workers - 1;
    worker.reset(new hgpd::Worker(options, model->request_limits(), &holder, &capture, &stats));
    for (int w = 1; w < workers; ++w) {
      options.index = w;
      helpers.emplace_back(new hgpd::Worker(options, model->request_limits(), &holder, &capture, &stats));
    }
    intake.reset(new hgpd::RequestIntake(&holder, queue.get(), &capture, &stats));
  }
  // Receives the bytes and serves whatever that queued, on this thread.
  void submit(const std::vector<uint8_t>& bytes) {
    intake->on_message(bytes.data(), bytes.size(), hgpd::monotonic_ns());
    while (queue->depth() > 0) {
      hgpd::RequestSlot* slot = queue->pop();
      worker->serve(*slot);
      queue->recycle(slot);
    }
  }
  uint32_t checksum() const { return holder.get()->info().checksum; }

  TempFile file;
  hgpd::ServingLimits limits;
  hgpd::ModelHolder holder;
  hgpd::DaemonStats stats;
  CapturingSink capture;
  std::unique_ptr<hgpd::RequestQueue> queue;
  std::unique_ptr<hgpd::Worker> worker;
  std::vector<std::unique_ptr<hgpd::Worker>> helpers;
  std::unique_ptr<hgpd::RequestIntake> intake;
};

}  // namespace hgpd_test
