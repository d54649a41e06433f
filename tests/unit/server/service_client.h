// Requests to a Service on a Dispatcher, without a transport (the tests of
// recovery and of se3 sessions): a Client sends frames and waits for their
// responses, a Daemon is a service recovered from its data directory.
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>

#include "service.h"
#include "sigmad/proto/dispatcher.h"

namespace sigmad::server::test_util {

using nlohmann::json;

constexpr auto kDeadline = std::chrono::seconds(60);

// Requests to a dispatcher; the responses come back on any thread, later.
class Client {
 public:
  explicit Client(Dispatcher& dispatcher) : dispatcher_(dispatcher) {}

  // Sends a request and returns its id; `on_response` (if given) runs with
  // the response on the thread that delivers it.
  int Send(const std::string& method, const json& params,
           std::function<void(const json&)> on_response = {}) {
    const int id = next_id_++;
    const json request = {
        {"jsonrpc", "2.0"}, {"id", id}, {"method", method}, {"params", params}};
    std::shared_ptr<Box> box = box_;
    dispatcher_.HandleFrame(
        request.dump(), connection_,
        [box, on_response = std::move(on_response)](std::string line) {
          json response = json::parse(line);
          if (on_response) on_response(response);
          const int id = response.at("id").get<int>();
          std::lock_guard<std::mutex> lock(box->mutex);
          box->responses[id] = std::move(response);
          box->cv.notify_all();
        });
    return id;
  }
  // The whole response of request `id` (null after the deadline).
  json Wait(int id) {
    std::unique_lock<std::mutex> lock(box_->mutex);
    if (!box_->cv.wait_for(lock, kDeadline,
                           [&] { return box_->responses.count(id) > 0; })) {
      ADD_FAILURE() << "no response to request " << id;
      return nullptr;
    }
    json response = std::move(box_->responses[id]);
    box_->responses.erase(id);
    return response;
  }
  // The result (a test failure if it is an error).
  json Result(int id) {
    json response = Wait(id);
    if (!response.contains("result")) {
      ADD_FAILURE() << "request " << id << " failed: " << response.dump();
      return nullptr;
    }
    return response["result"];
  }
  json Call(const std::string& method, const json& params) {
    return Result(Send(method, params));
  }
  // The error object (a test failure if it succeeded).
  json CallError(const std::string& method, const json& params) {
    json response = Wait(Send(method, params));
    if (!response.contains("error")) {
      ADD_FAILURE() << method << " succeeded: " << response.dump();
      return nullptr;
    }
    return response["error"];
  }

 private:
  struct Box {
    std::mutex mutex;
    std::condition_variable cv;
    std::map<int, json> responses;
  };
  Dispatcher& dispatcher_;
  std::shared_ptr<ConnectionState> connection_ =
      std::make_shared<ConnectionState>();
  std::shared_ptr<Box> box_ = std::make_shared<Box>();
  int next_id_ = 1;
};

// A service on a dispatcher, recovered from its data directory.
struct Daemon {
  explicit Daemon(const ServiceOptions& options)
      : service(std::make_unique<Service>(options)) {
    recovered = service->Recover();
    service->Register(dispatcher);
  }
  Dispatcher dispatcher;  // outlives the service
  std::unique_ptr<Service> service;
  RecoverySummary recovered;
  Client client{dispatcher};
};

}  // namespace sigmad::server::test_util
