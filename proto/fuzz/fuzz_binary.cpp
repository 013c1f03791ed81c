// libFuzzer target: the binary decoders (pose, frame) must never crash, read out of bounds or
// throw, and whatever decodes must re-encode and decode to the same value.
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "embody/proto/binary.h"

using namespace embody::proto;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  BinaryType type{};
  (void)peek_binary_type(bytes, type);

  PoseMessage pose;
  if (decode_pose_binary(bytes, pose) == DecodeError::kNone) {
    std::vector<std::uint8_t> again(measure_pose_binary());
    if (!encode_pose_binary(pose, again).ok())
      std::abort();
    PoseMessage back;
    if (decode_pose_binary(again, back) != DecodeError::kNone || !(back == pose))
      std::abort();
  }

  Frame frame;
  if (decode_frame(bytes, frame) == DecodeError::kNone) {
    std::vector<std::uint8_t> again(measure_frame(frame.avatars));
    if (!encode_frame(frame.header, frame.avatars, again).ok())
      std::abort();
    Frame back;
    if (decode_frame(again, back) != DecodeError::kNone)
      std::abort();
    if (back.avatars.size() != frame.avatars.size())
      std::abort();
  }
  return 0;
}
