#pragma once
#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace agsp::leg_controller {

/// \brief Runs slow loads (policy or predictor files) on its own thread, newest request first.
///
/// request() returns at once; the thread calls `load(path)` for the latest requested path
/// (requests that arrive while a load runs collapse into one). The control path never waits:
/// `load` is expected to build the new object and swap a pointer. The destructor joins.
class BackgroundLoader {
 public:
  explicit BackgroundLoader(std::function<void(const std::string&)> load)
      : load_(std::move(load)), thread_([this] { loop(); }) {}
  ~BackgroundLoader() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  BackgroundLoader(const BackgroundLoader&) = delete;
  BackgroundLoader& operator=(const BackgroundLoader&) = delete;

  void request(const std::string& path) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      next_ = path;
      pending_ = true;
    }
    cv_.notify_all();
  }

 private:
  void loop() {
    std::unique_lock<std::mutex> lock(mutex_);
    while (true) {
      cv_.wait(lock, [this] { return stop_ || pending_; });
      if (stop_) return;
      const std::string path = next_;
      pending_ = false;
      lock.unlock();
      load_(path);
      lock.lock();
    }
  }

  std::function<void(const std::string&)> load_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::string next_;
  bool pending_ = false, stop_ = false;
  std::thread thread_;  // last: starts after the members it uses
};

}  // namespace agsp::leg_controller
