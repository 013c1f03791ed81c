// docs/protocol.md §5 works one smallest-three rotation through bit by bit. The example is made
// here from the real encoder (quantize_rotation and encode_frame), and this test fails when the
// text between the page's "smallest-three example" markers differs, printing the text to paste.
#include <gtest/gtest.h>

#include <bitset>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "embody/proto/binary.h"

namespace embody::proto {
namespace {

constexpr char kBegin[] = "<!-- smallest-three example: begin";
constexpr char kEnd[] = "<!-- smallest-three example: end -->";

std::string format(const char* fmt, auto... args) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

std::string bits(std::uint32_t value, int count) {
  return std::bitset<32>(value).to_string().substr(32 - count);
}

// The example: a hips rotation whose largest component is y and negative, so both the index and
// the sign rule show.
std::string worked_example() {
  const Quat q{0.18f, -0.78f, 0.12f, 0.59f};
  const double c[4] = {q.x, q.y, q.z, q.w};
  const double norm = std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2] + c[3] * c[3]);
  const std::uint32_t code = quantize_rotation(q);
  const std::uint32_t index = code >> 27;
  const std::uint32_t kept[3] = {(code >> 18) & 511u, (code >> 9) & 511u, code & 511u};
  const char* names = "xyzw";
  char kept_names[3] = {};
  for (std::uint32_t j = 0, n = 0; j < 4; ++j) {
    if (j != index)
      kept_names[n++] = names[j];
  }
  const double sign = c[index] < 0 ? -1.0 : 1.0;

  AvatarState avatar;
  avatar.avatar_id = 7;
  avatar.rotations_ls[0] = q;  // the other 21 joints: identity
  std::vector<std::uint8_t> frame(measure_frame({&avatar, 1}));
  EXPECT_TRUE(encode_frame(FrameHeader{}, {&avatar, 1}, frame).ok());
  const std::size_t block = kFrameHeaderBytes + 13;  // id 2, last seq 4, flags 1, root 6
  const std::uint32_t identity = quantize_rotation(Quat{});

  Quat back;
  EXPECT_EQ(dequantize_rotation(code, back), DecodeError::kNone);

  std::ostringstream out;
  out << "q = [x, y, z, w] = [0.18, -0.78, 0.12, 0.59]\n";
  out << format("q / ‖q‖ = [%.6f, %.6f, %.6f, %.6f]\n", c[0] / norm, c[1] / norm, c[2] / norm,
                c[3] / norm);
  out << format("dropped: i = %u (%c, the largest |component|; x = 0, y = 1, z = 2, w = 3)\n",
                index, names[index]);
  out << format("s = %+.0f (q[i] %s 0)\n", sign, sign < 0 ? "<" : ">=");
  out << "kept, in index order:";
  int k = 0;
  for (std::uint32_t j = 0; j < 4; ++j) {
    if (j == index)
      continue;
    const double v = sign * c[j] / norm;
    out << format("%s%c: s·q = %+.6f -> floor(%+.6f · 255 / (1/√2) + 0.5) + 255 = %u",
                  k ? "" : "\n  ", names[j], v, v, kept[k]);
    out << (k < 2 ? "\n  " : "\n");
    ++k;
  }
  out << format("code = i << 27 | %c << 18 | %c << 9 | %c = 0x%08X\n", kept_names[0], kept_names[1],
                kept_names[2], code);
  out << "bits 28..0 = " << bits(index, 2) << " " << bits(kept[0], 9) << " " << bits(kept[1], 9)
      << " " << bits(kept[2], 9) << "\n";
  out << "             i  " << kept_names[0] << "         " << kept_names[1] << "         "
      << kept_names[2] << "\n";
  out << "in the frame, hips (joint 0) is bits 0-28 of the rotation block, which starts at the\n"
         "avatar's byte 13 (frame byte 29 for the first avatar), lowest bit first:\n";
  out << format("  bytes 13..16 = %02X %02X %02X %02X", frame[block], frame[block + 1],
                frame[block + 2], frame[block + 3]);
  out << format(
      "  (byte 16: code bits 24-28 in its bits 0-4; its bits 5-7 are the\n"
      "  lowest 3 bits of spine's code, here identity = 0x%08X)\n",
      identity);
  out << format(
      "decode: [%.6f, %.6f, %.6f, %.6f] (the dropped component rebuilt >= 0: -q, the\n"
      "  same rotation)\n",
      back.x, back.y, back.z, back.w);
  return out.str();
}

TEST(ProtocolDoc, SmallestThreeWorkedExampleIsWhatTheEncoderWrites) {
  std::ifstream in(EMBODY_PROTOCOL_MD);
  ASSERT_TRUE(in) << EMBODY_PROTOCOL_MD;
  std::stringstream page;
  page << in.rdbuf();
  const std::string text = page.str();
  const auto begin = text.find(kBegin);
  ASSERT_NE(begin, std::string::npos) << "no '" << kBegin << "' marker in protocol.md";
  const auto fence = text.find("```\n", begin);
  const auto end = text.find(kEnd, begin);
  ASSERT_NE(fence, std::string::npos);
  ASSERT_NE(end, std::string::npos);
  const auto body_begin = fence + 4;
  const auto body_end = text.rfind("```\n", end);
  ASSERT_GT(body_end, body_begin);
  const std::string expected = worked_example();
  EXPECT_EQ(text.substr(body_begin, body_end - body_begin), expected)
      << "protocol.md §5's example should read:\n```\n"
      << expected << "```";
}

// The example is worth showing: the dropped component is not w and is negative.
TEST(ProtocolDoc, TheWorkedExampleDropsANegativeNonWComponent) {
  const std::uint32_t code = quantize_rotation(Quat{0.18f, -0.78f, 0.12f, 0.59f});
  EXPECT_EQ(code >> 27, 1u);
}

}  // namespace
}  // namespace embody::proto
