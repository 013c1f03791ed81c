// embody-replay end to end: two bots replay a bundled clip into a real server for a few seconds.
#include <string>

#include <gtest/gtest.h>

#include "embody_test_command.h"
#include "server_process.h"

namespace {

using embody::test::run_command;

TEST(ReplayCli, HelpNamesEveryFlagTheComposeFileUses) {
  int status = 0;
  const std::string out = run_command(std::string(EMBODY_REPLAY_BINARY) + " --help", status);
  EXPECT_EQ(status, 0);
  for (const char* flag : {"--url", "--room", "--users", "--loop", "--rate", "--start-offset",
                           "--speed", "--spread", "--duration"}) {
    EXPECT_NE(out.find(flag), std::string::npos) << flag;
  }
}

TEST(ReplayCli, RefusesMissingFilesWithUsageError) {
  int status = 0;
  const std::string out =
      run_command(std::string(EMBODY_REPLAY_BINARY) + " --users 2 /nonexistent.bvh 2>&1", status);
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_NE(out.find("/nonexistent.bvh"), std::string::npos);
}

TEST(ReplayCli, BotsJoinAndReceiveFrames) {
  embody::test::ServerProcess server;
  ASSERT_TRUE(server.started());
  int status = 0;
  const std::string out = run_command(
      std::string(EMBODY_REPLAY_BINARY) + " --url " + server.url() +
          " --room replay-test --users 2 --loop --duration 3 --progress 1 " + EMBODY_MOCAP_DIR +
          "/cc_006_01_walk.bvh " + EMBODY_MOCAP_DIR + "/cc_007_04_slow_walk.bvh 2>&1",
      status);
  EXPECT_EQ(WEXITSTATUS(status), 0) << out;
  EXPECT_NE(out.find("joined 2/2"), std::string::npos) << out;
  EXPECT_EQ(out.find("server error"), std::string::npos) << out;
  const auto done = out.find("frames received");
  ASSERT_NE(done, std::string::npos) << out;
}

}  // namespace
