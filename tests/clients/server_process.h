// Starts the real embody-server on 127.0.0.1 with an ephemeral port (or a given one) for the
// client tests, and always stops it (SIGTERM, then SIGKILL after 3 s) when destroyed.
#pragma once

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace embody::test {

class ServerProcess {
 public:
  // Starts the server; port 0 picks an ephemeral one. started() says whether it listens.
  explicit ServerProcess(std::uint16_t port = 0, std::vector<std::string> extra = {}) {
    static int counter = 0;
    port_file_ = (std::filesystem::temp_directory_path() /
                  ("embody-client-test-" + std::to_string(::getpid()) + "-" +
                   std::to_string(counter++) + ".port"))
                     .string();
    std::filesystem::remove(port_file_);
    std::vector<std::string> args = {
        EMBODY_SERVER_BINARY, "--listen", "127.0.0.1",   "--port", std::to_string(port),
        "--port-file",        port_file_, "--log-level", "warn"};
    for (auto& e : extra)
      args.push_back(std::move(e));
    std::vector<char*> argv;
    for (auto& a : args)
      argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, argv[0], nullptr, nullptr, argv.data(), environ) != 0) {
      pid_ = -1;
      return;
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (std::chrono::steady_clock::now() < deadline) {
      std::ifstream in(port_file_);
      int p = 0;
      if (in >> p && p > 0) {
        port_ = static_cast<std::uint16_t>(p);
        return;
      }
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  ~ServerProcess() { stop(); }
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  bool started() const { return pid_ > 0 && port_ != 0; }
  pid_t pid() const { return pid_; }
  std::uint16_t port() const { return port_; }
  std::string url() const { return "ws://127.0.0.1:" + std::to_string(port_) + "/v1/avatar"; }

  void stop() {
    if (pid_ <= 0)
      return;
    ::kill(pid_, SIGTERM);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(3);
    int status = 0;
    while (waitpid(pid_, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() > deadline) {
        ::kill(pid_, SIGKILL);
        waitpid(pid_, &status, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    pid_ = -1;
    std::filesystem::remove(port_file_);
  }

 private:
  pid_t pid_ = -1;
  std::uint16_t port_ = 0;
  std::string port_file_;
};

}  // namespace embody::test
