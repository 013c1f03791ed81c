#include "embody/client/backoff.h"

#include <gtest/gtest.h>

#include "embody/client/connection.h"

namespace embody::client {
namespace {

using std::chrono::milliseconds;

TEST(Backoff, GrowsByTheFactorUpToTheCap) {
  Backoff b({milliseconds(100), milliseconds(1000), 2.0, 0.0});
  EXPECT_EQ(b.next(), milliseconds(100));
  EXPECT_EQ(b.next(), milliseconds(200));
  EXPECT_EQ(b.next(), milliseconds(400));
  EXPECT_EQ(b.next(), milliseconds(800));
  EXPECT_EQ(b.next(), milliseconds(1000));
  EXPECT_EQ(b.next(), milliseconds(1000));
  b.reset();
  EXPECT_EQ(b.next(), milliseconds(100));
}

TEST(Backoff, JitterOnlyShortensWithinItsShare) {
  Backoff b({milliseconds(1000), milliseconds(1000), 2.0, 0.25}, 42);
  bool varied = false;
  milliseconds first = b.next();
  for (int i = 0; i < 100; ++i) {
    const milliseconds d = b.next();
    EXPECT_GE(d.count(), 750);
    EXPECT_LE(d.count(), 1000);
    varied = varied || d != first;
  }
  EXPECT_TRUE(varied);
}

TEST(ShouldReconnect, RetriesTransportOverloadServerErrorsAndIdleButNotClientErrorsOrLeaving) {
  EXPECT_TRUE(should_reconnect({0, "connection refused", false, false}));
  EXPECT_TRUE(should_reconnect({1006, "eof", true, false}));
  EXPECT_TRUE(should_reconnect({1001, "going away", true, false}));
  EXPECT_TRUE(should_reconnect({4101, "slow consumer", true, false}));
  EXPECT_TRUE(should_reconnect({4200, "server error", true, false}));
  EXPECT_FALSE(should_reconnect({4001, "bad token", true, false}));
  EXPECT_FALSE(should_reconnect({4007, "invalid input", true, false}));
  EXPECT_FALSE(should_reconnect({1009, "too big", true, false}));
  // The codes every client agrees on (proto/spec/wire.json "reconnect").
  EXPECT_TRUE(should_reconnect({1011, "internal error", true, false}));
  EXPECT_TRUE(should_reconnect({4902, "idle timeout", true, false}));
  EXPECT_FALSE(should_reconnect({1000, "normal", true, false}));
  EXPECT_FALSE(should_reconnect({4900, "left", true, false}));
  EXPECT_FALSE(should_reconnect({4901, "replaced", true, false}));
  EXPECT_FALSE(should_reconnect({1000, "bye", true, true}));
}

}  // namespace
}  // namespace embody::client
