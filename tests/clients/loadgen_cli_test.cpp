// embody-loadgen end to end: a short run with every fault mode against a real server.
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "embody_test_command.h"
#include "server_process.h"

namespace {

using embody::test::run_command;

const std::string kLoadgen = EMBODY_LOADGEN_BINARY;

TEST(LoadgenCli, HelpDocumentsLoadFaultsAndVerdicts) {
  int status = 0;
  const std::string out = run_command(kLoadgen + " --help", status);
  EXPECT_EQ(status, 0);
  for (const char* flag : {"--users", "--room-size", "--rate", "--ramp", "--duration",
                           "--max-connections", "--allow-remote", "--stalled", "--churn",
                           "--invalid", "--json", "--server-pid", "--fail-p99-ms"}) {
    EXPECT_NE(out.find(flag), std::string::npos) << flag;
  }
}

TEST(LoadgenCli, RefusesRemoteHostsAndTooManyConnections) {
  int status = 0;
  std::string out = run_command(kLoadgen + " --url ws://10.1.2.3:8080/v1/avatar 2>&1", status);
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_NE(out.find("--allow-remote"), std::string::npos) << out;
  out = run_command(kLoadgen + " --users 11 --max-connections 10 2>&1", status);
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_NE(out.find("--max-connections"), std::string::npos) << out;
}

TEST(LoadgenCli, ShortRunWithEveryFaultModeReportsHealthyUsersApart) {
  embody::test::ServerProcess server;
  ASSERT_TRUE(server.started());
  const std::string json =
      (std::filesystem::temp_directory_path() / "embody-loadgen-test.json").string();
  int status = 0;
  const std::string out = run_command(
      kLoadgen + " --url " + server.url() +
          " --users 20 --room-size 10 --ramp 0.5 --warmup 0.5 --duration 2.5 --stalled 0.1"
          " --churn 0.1 --churn-period 0.5 --invalid 0.1 --progress 0 --json " +
          json + " 2>&1",
      status);
  EXPECT_EQ(WEXITSTATUS(status), 0) << out;
  std::ifstream in(json);
  const nlohmann::json doc = nlohmann::json::parse(in, nullptr, false);
  ASSERT_FALSE(doc.is_discarded()) << out;
  const auto& groups = doc["groups"];
  EXPECT_EQ(groups["healthy"]["users"], 14);
  EXPECT_EQ(groups["healthy"]["joined"], 14);
  EXPECT_GT(groups["healthy"]["latency_ms"]["samples"].get<int>(), 100);
  EXPECT_GT(groups["healthy"]["frames_per_s_mean"].get<double>(), 30.0);
  EXPECT_EQ(groups["stalled"]["users"], 2);
  EXPECT_GT(groups["churn"]["churn_cycles"].get<int>(), 0);
  EXPECT_GT(groups["invalid"]["invalid_poses_sent"].get<int>(), 0);
  EXPECT_EQ(doc["tick_rate_hz"], 60);
  EXPECT_GT(doc["metrics"]["ticks"].get<double>(), 0.0);
  EXPECT_GT(doc["metrics"]["poses_rejected"].get<double>(), 0.0);  // the invalid senders'
  EXPECT_EQ(doc["users"].size(), 20u);
  std::filesystem::remove(json);
}

// By default the load generator sends poses at the tick rate of the welcome (30 Hz here), and
// with --server-pid it reports the server's CPU per message over the window.
TEST(LoadgenCli, PacesAtTheWelcomesTickRateAndReportsTheServersCostPerMessage) {
  embody::test::ServerProcess server(0, {"--tick-hz", "30"});
  ASSERT_TRUE(server.started());
  const std::string json =
      (std::filesystem::temp_directory_path() / "embody-loadgen-rate-test.json").string();
  int status = 0;
  const std::string out =
      run_command(kLoadgen + " --url " + server.url() +
                      " --users 10 --room-size 10 --ramp 0.2 --warmup 0.5 --duration 2 --progress 0"
                      " --server-pid " +
                      std::to_string(server.pid()) + " --json " + json + " 2>&1",
                  status);
  EXPECT_EQ(WEXITSTATUS(status), 0) << out;
  std::ifstream in(json);
  const nlohmann::json doc = nlohmann::json::parse(in, nullptr, false);
  ASSERT_FALSE(doc.is_discarded()) << out;
  EXPECT_EQ(doc["tick_rate_hz"], 30);
  EXPECT_EQ(doc["config"]["rate_hz"], 30.0);
  EXPECT_TRUE(doc["config"]["rate_follows_tick"].get<bool>());
  const auto& s = doc["server_process"];
  // 10 users: ~300 poses in and ~300 frames out a second (a loaded machine may lose a few).
  EXPECT_GT(s["messages_in_per_s"].get<double>(), 200.0);
  EXPECT_LT(s["messages_in_per_s"].get<double>(), 330.0);  // not 72 Hz: that would be 720
  EXPECT_GT(s["messages_out_per_s"].get<double>(), 200.0);
  EXPECT_LT(s["messages_out_per_s"].get<double>(), 330.0);
  EXPECT_GE(s["cpu_us_per_message"].get<double>(), 0.0);
  EXPECT_NEAR(
      s["cpu_pct_of_one_core"].get<double>(),
      s["cpu_user_pct_of_one_core"].get<double>() + s["cpu_kernel_pct_of_one_core"].get<double>(),
      1e-6);
  EXPECT_GT(doc["loadgen_pacing_steps"].get<double>(), 0.0);
  EXPECT_NE(out.find("us of CPU per message"), std::string::npos) << out;
  EXPECT_NE(out.find("pacing:"), std::string::npos) << out;
  std::filesystem::remove(json);
}

}  // namespace
