// Runs a shell command for the CLI end-to-end tests and captures what it prints.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace embody::test {

// The command's standard output (append "2>&1" to capture stderr too); `status` is pclose()'s
// wait status (WEXITSTATUS gives the exit code), -1 when the command could not be started.
inline std::string run_command(const std::string& command, int& status) {
  std::string out;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) {
    status = -1;
    return out;
  }
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe) != nullptr)
    out += buffer.data();
  status = ::pclose(pipe);
  return out;
}

}  // namespace embody::test
