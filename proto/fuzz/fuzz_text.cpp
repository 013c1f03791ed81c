// libFuzzer target: the JSON decoders (client and server direction) and the token parser must
// never crash or throw; whatever decodes must re-encode to JSON that decodes to the same value.
#include <cstdint>
#include <cstdlib>
#include <string_view>
#include <variant>

#include "embody/proto/text.h"
#include "embody/proto/token.h"

using namespace embody::proto;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);

  ClientMessage client;
  if (decode_client_text(text, client) == DecodeError::kNone) {
    const std::string again = std::visit([](const auto& m) { return to_text(m); }, client);
    ClientMessage back;
    if (again.empty() || decode_client_text(again, back) != DecodeError::kNone)
      std::abort();
    if (!(back == client))
      std::abort();
  }

  ServerMessage server;
  if (decode_server_text(text, server) == DecodeError::kNone) {
    const std::string again = std::visit([](const auto& m) { return to_text(m); }, server);
    ServerMessage back;
    if (again.empty() || decode_server_text(again, back) != DecodeError::kNone)
      std::abort();
    if (!(back == server))
      std::abort();
  }

  JoinToken token;
  (void)parse_join_token(text, token);
  return 0;
}
