// What the connection puts in its upgrade request line: the URL's path and query with the join's
// room appended (docs/protocol.md §1, "The room in the URL"), read by a bare TCP listener on
// 127.0.0.1 that never answers the handshake.
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/read_until.hpp>
#include <boost/asio/streambuf.hpp>

#include <chrono>
#include <istream>
#include <memory>
#include <optional>
#include <string>

#include <gtest/gtest.h>

#include "embody/client/connection.h"
#include "embody/client/url.h"

namespace asio = boost::asio;
using asio::ip::tcp;

namespace {

class Silent : public embody::client::ConnectionHandler {};

// The request line ("GET /v1/avatar?... HTTP/1.1") a connection to `url` with `room` sends.
std::string request_line_for(const std::string& url, const std::string& room) {
  asio::io_context io;
  tcp::acceptor acceptor(io, tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
  const auto port = acceptor.local_endpoint().port();
  std::string text = url;
  text.replace(text.find("PORT"), 4, std::to_string(port));
  embody::client::ConnectionOptions options;
  options.url = *embody::client::parse_url(text);
  options.join.room = room;
  options.connect_timeout = std::chrono::milliseconds(2000);
  Silent handler;
  auto connection = embody::client::Connection::create(io, options, handler);

  tcp::socket peer(io);
  asio::streambuf request;
  std::string line;
  acceptor.async_accept(peer, [&](boost::system::error_code ec) {
    if (ec)
      return;
    asio::async_read_until(peer, request, "\r\n", [&](boost::system::error_code e, std::size_t) {
      if (e)
        return;
      std::istream in(&request);
      std::getline(in, line);
      if (!line.empty() && line.back() == '\r')
        line.pop_back();
      connection->abort();
      io.stop();  // the line is all this test wants
    });
  });
  connection->start();
  io.run_for(std::chrono::seconds(5));
  return line;
}

}  // namespace

TEST(ConnectionTarget, NamesTheJoinsRoomInTheUpgradeUrl) {
  EXPECT_EQ(request_line_for("ws://127.0.0.1:PORT/v1/avatar", "lobby"),
            "GET /v1/avatar?room=lobby HTTP/1.1");
  EXPECT_EQ(request_line_for("ws://127.0.0.1:PORT/v1/avatar?token=a.b.1.s", "attic"),
            "GET /v1/avatar?token=a.b.1.s&room=attic HTTP/1.1");
}

TEST(ConnectionTarget, KeepsARoomTheUrlAlreadyNames) {
  EXPECT_EQ(request_line_for("ws://127.0.0.1:PORT/v1/avatar?room=attic", "lobby"),
            "GET /v1/avatar?room=attic HTTP/1.1");
}
