#include "app/config.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include "net/token.h"

namespace embody::server {
namespace {

const char* no_env(const char*) {
  return nullptr;
}
const char* some_env(const char* name) {
  if (std::strcmp(name, "EMBODY_TICK_HZ") == 0)
    return "90";
  if (std::strcmp(name, "EMBODY_PORT") == 0)
    return "9000";
  return nullptr;
}

TEST(Config, FlagsOverrideEnvironmentWhichOverridesDefaults) {
  const char* argv[] = {"embody-server", "--port", "7000", "--demo=3"};
  const Config c = load_config(4, argv, some_env);
  EXPECT_EQ(c.port, 7000);
  EXPECT_EQ(c.tick_hz, 90);
  EXPECT_EQ(c.demo_bots, 3);
}

TEST(Config, TheGaitIsAutoByDefaultAndOnlyAutoMatchOrRules) {
  const char* none[] = {"embody-server"};
  EXPECT_EQ(load_config(1, none, no_env).gait, "auto");
  for (const char* gait : {"auto", "match", "rules"}) {
    const char* argv[] = {"embody-server", "--gait", gait};
    EXPECT_NO_THROW(load_config(3, argv, no_env).validate()) << gait;
  }
  const char* bad[] = {"embody-server", "--gait", "physics"};
  EXPECT_THROW(load_config(3, bad, no_env).validate(), ConfigError);
}

TEST(Config, JsonFileSitsBetweenDefaultsAndEnvironment) {
  const char* path = "/tmp/embody-config-test.json";
  std::ofstream(path)
      << R"({"tick_hz": 30, "allowed_origin": ["https://a.example", "https://b.example"],
                           "allow_insecure_public": true})";
  const char* argv[] = {"embody-server", "--config", path};
  const Config c = load_config(3, argv, no_env);
  EXPECT_EQ(c.tick_hz, 30);
  EXPECT_EQ(c.allowed_origins.size(), 2u);
  EXPECT_TRUE(c.allow_insecure_public);
  std::remove(path);
}

TEST(Config, UnknownFlagsAndOutOfRangeValuesAreErrors) {
  const char* bad[] = {"embody-server", "--no-such-flag"};
  EXPECT_THROW(load_config(2, bad, no_env), ConfigError);
  const char* fast[] = {"embody-server", "--tick-hz", "240"};
  EXPECT_THROW(load_config(3, fast, no_env).validate(), ConfigError);
}

TEST(Config, PublicListenNeedsASecretOrAnExplicitOverride) {
  const char* open[] = {"embody-server", "--listen", "0.0.0.0"};
  EXPECT_THROW(load_config(3, open, no_env).validate(), ConfigError);
  const char* secret[] = {"embody-server", "--listen", "0.0.0.0", "--token-secret", "s"};
  EXPECT_NO_THROW(load_config(5, secret, no_env).validate());
  const char* insecure[] = {"embody-server", "--listen", "0.0.0.0", "--allow-insecure-public"};
  EXPECT_NO_THROW(load_config(4, insecure, no_env).validate());
}

TEST(Config, TheListenAddressIsAnAddressWithoutAPort) {
  for (const char* address : {"127.0.0.1", "::1", "localhost"}) {
    const char* argv[] = {"embody-server", "--listen", address};
    EXPECT_NO_THROW(load_config(3, argv, no_env).validate()) << address;
  }
  const char* with_port[] = {"embody-server", "--listen", "127.0.0.1:8080"};
  try {
    load_config(3, with_port, no_env).validate();
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "--listen must be an IP address or localhost, not '127.0.0.1:8080' (the port is "
              "--port)");
  }
  const char* name[] = {"embody-server", "--listen", "example.org"};
  EXPECT_THROW(load_config(3, name, no_env).validate(), ConfigError);
}

TEST(Config, HelpNamesEveryEnvironmentVariable) {
  const std::string help = config_help();
  EXPECT_NE(help.find("EMBODY_TOKEN_SECRET"), std::string::npos);
  EXPECT_NE(help.find("--stall-timeout-ms"), std::string::npos);
}

TEST(Token, ASignedTokenVerifiesAndATamperedOneDoesNot) {
  TokenVerifier v("secret");
  const std::string t = v.sign("room-1", "alice", 2000000000);
  EXPECT_EQ(v.verify(t, "room-1", 1900000000), TokenStatus::kOk);
  EXPECT_EQ(v.verify(t, "room-2", 1900000000), TokenStatus::kRoomMismatch);
  EXPECT_EQ(v.verify(t, "room-1", 2100000000), TokenStatus::kExpired);
  EXPECT_EQ(TokenVerifier("other").verify(t, "room-1", 1900000000), TokenStatus::kBadSignature);
  EXPECT_EQ(v.verify("garbage", "", 0), TokenStatus::kMalformed);
  EXPECT_EQ(v.verify("", "", 0), TokenStatus::kMissing);
}

}  // namespace
}  // namespace embody::server
