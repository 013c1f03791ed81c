#include "embody/client/url.h"

#include <gtest/gtest.h>

namespace embody::client {
namespace {

TEST(Url, ParsesHostPortAndPath) {
  auto url = parse_url("ws://127.0.0.1:8080/v1/avatar?token=a.b");
  ASSERT_TRUE(url);
  EXPECT_FALSE(url->tls);
  EXPECT_EQ(url->host, "127.0.0.1");
  EXPECT_EQ(url->port, 8080);
  EXPECT_EQ(url->target, "/v1/avatar?token=a.b");
  EXPECT_EQ(url->host_header(), "127.0.0.1:8080");
}

TEST(Url, DefaultsPortsAndPathByScheme) {
  auto ws = parse_url("ws://example.org");
  auto wss = parse_url("wss://example.org?x=1");
  ASSERT_TRUE(ws && wss);
  EXPECT_EQ(ws->port, 80);
  EXPECT_EQ(ws->target, "/");
  EXPECT_TRUE(wss->tls);
  EXPECT_EQ(wss->port, 443);
  EXPECT_EQ(wss->target, "/?x=1");
}

TEST(Url, ParsesBracketedIpv6) {
  auto url = parse_url("ws://[::1]:9000/v1/avatar");
  ASSERT_TRUE(url);
  EXPECT_EQ(url->host, "::1");
  EXPECT_EQ(url->port, 9000);
  EXPECT_EQ(url->host_header(), "[::1]:9000");
}

TEST(Url, RefusesOtherSchemesBadPortsAndSpaces) {
  std::string error;
  EXPECT_FALSE(parse_url("http://127.0.0.1/", &error));
  EXPECT_NE(error.find("ws://"), std::string::npos);
  EXPECT_FALSE(parse_url("ws://127.0.0.1:0/"));
  EXPECT_FALSE(parse_url("ws://127.0.0.1:65536/"));
  EXPECT_FALSE(parse_url("ws://127.0.0.1:80x/"));
  EXPECT_FALSE(parse_url("ws://:80/"));
  EXPECT_FALSE(parse_url("ws://a b/"));
  EXPECT_FALSE(parse_url("ws://user@host/"));
}

TEST(Url, LoopbackHostsAreOnlyLoopback) {
  EXPECT_TRUE(is_loopback_host("127.0.0.1"));
  EXPECT_TRUE(is_loopback_host("127.1.2.3"));
  EXPECT_TRUE(is_loopback_host("localhost"));
  EXPECT_TRUE(is_loopback_host("::1"));
  EXPECT_FALSE(is_loopback_host("127.example.com"));
  EXPECT_FALSE(is_loopback_host("10.0.0.1"));
  EXPECT_FALSE(is_loopback_host("server"));
}

}  // namespace
}  // namespace embody::client

// The connection names the join's room in the upgrade (docs/protocol.md §1) without disturbing a
// query the caller wrote, and never twice.
TEST(Url, WithQueryParamAppendsTheRoomUnlessTheQueryHasOne) {
  using embody::client::with_query_param;
  EXPECT_EQ(with_query_param("/v1/avatar", "room", "lobby"), "/v1/avatar?room=lobby");
  EXPECT_EQ(with_query_param("/v1/avatar?token=a.b", "room", "lobby"),
            "/v1/avatar?token=a.b&room=lobby");
  EXPECT_EQ(with_query_param("/v1/avatar?", "room", "lobby"), "/v1/avatar?room=lobby");
  EXPECT_EQ(with_query_param("/v1/avatar?room=attic", "room", "lobby"), "/v1/avatar?room=attic");
  EXPECT_EQ(with_query_param("/v1/avatar?x=1&room=attic", "room", "lobby"),
            "/v1/avatar?x=1&room=attic");
  EXPECT_EQ(with_query_param("/v1/avatar?roomy=1", "room", "lobby"),
            "/v1/avatar?roomy=1&room=lobby");
}
