// The recorded-report device: format errors, timed playback, unplug/plug, looping.
#include "embody/hid_bridge/recorded_device.h"

#include <gtest/gtest.h>

#include <array>

#include "hid_bridge_test_util.h"

namespace embody::hid_bridge {
namespace {

std::string error_of(const std::string& text) {
  try {
    parse_recording(text, "r.hidrec");
  } catch (const RecordingError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Recording, FormatErrorsNameTheLine) {
  EXPECT_EQ(error_of("hello\n"), "r.hidrec:1: first line must be \"embody-hidrec 1\"");
  EXPECT_EQ(error_of(""), "r.hidrec:1: empty file; first line must be \"embody-hidrec 1\"");
  EXPECT_EQ(error_of("embody-hidrec 1\n0.1 01\n0.05 02\n"), "r.hidrec:3: times must not decrease");
  EXPECT_EQ(error_of("embody-hidrec 1\n# c\nx 01\n"),
            "r.hidrec:3: expected a time in seconds, got \"x\"");
  EXPECT_EQ(error_of("embody-hidrec 1\n0 1g\n"),
            "r.hidrec:2: expected a byte as two hex digits, got \"1g\"");
  EXPECT_EQ(error_of("embody-hidrec 1\n0 unplug now\n"),
            "r.hidrec:2: unexpected \"now\" after unplug");
  EXPECT_EQ(error_of("embody-hidrec 1\n1 end\n2 01\n"),
            "r.hidrec:3: nothing may follow the \"end\" line");
}

TEST(Recording, ParsesReportsPlugEventsAndEnd) {
  const Recording r =
      parse_recording("embody-hidrec 1\n\n0 01 ff\n0.5 unplug\n0.75 plug\n2 end\n", "r");
  ASSERT_EQ(r.events.size(), 3u);
  EXPECT_EQ(r.events[0].bytes, (std::vector<std::uint8_t>{0x01, 0xff}));
  EXPECT_EQ(r.events[1].kind, RecordedEvent::Kind::kUnplug);
  EXPECT_EQ(r.events[2].kind, RecordedEvent::Kind::kPlug);
  EXPECT_DOUBLE_EQ(r.duration_s, 2.0);
}

TEST(Recording, FormatLineRoundTrips) {
  const std::array<std::uint8_t, 3> bytes{0x00, 0x7f, 0xab};
  const std::string line = format_recording_line(1.25, bytes);
  EXPECT_EQ(line, "1.250000 00 7f ab\n");
  const Recording r = parse_recording(std::string(kRecordingMagic) + "\n" + line, "r");
  EXPECT_EQ(r.events[0].bytes, (std::vector<std::uint8_t>(bytes.begin(), bytes.end())));
}

TEST(RecordedDevice, DeliversReportsWhenTheyAreDue) {
  ManualClock clock(100.0);
  RecordedOpener opener(parse_recording("embody-hidrec 1\n0 01\n0.5 02\n", "r"), clock, 100.0,
                        false);
  Profile unused;
  auto dev = opener.open(unused);
  ASSERT_TRUE(dev);
  std::array<std::uint8_t, 8> buf{};
  ReadResult r = dev->read(buf, 0.0);
  ASSERT_EQ(r.status, ReadStatus::kReport);
  EXPECT_EQ(buf[0], 0x01);
  EXPECT_EQ(dev->read(buf, 0.0).status, ReadStatus::kTimeout);
  // A read with a timeout waits (the manual clock advances) until the next report is due.
  r = dev->read(buf, 1.0);
  ASSERT_EQ(r.status, ReadStatus::kReport);
  EXPECT_EQ(buf[0], 0x02);
  EXPECT_NEAR(clock.now_s(), 100.5, 1e-3);
  EXPECT_EQ(dev->read(buf, 1.0).status, ReadStatus::kTimeout);  // past the end: silence
}

TEST(RecordedDevice, UnplugDisconnectsAndPlugLetsItOpenAgain) {
  ManualClock clock;
  RecordedOpener opener(parse_recording("embody-hidrec 1\n0 01\n1 unplug\n2 plug\n2.5 03\n", "r"),
                        clock, 0.0, false);
  Profile unused;
  auto dev = opener.open(unused);
  std::array<std::uint8_t, 8> buf{};
  EXPECT_EQ(dev->read(buf, 0.0).status, ReadStatus::kReport);
  clock.advance(1.0);
  EXPECT_EQ(dev->read(buf, 0.0).status, ReadStatus::kDisconnected);
  EXPECT_EQ(dev->read(buf, 0.0).status, ReadStatus::kDisconnected);
  EXPECT_FALSE(opener.open(unused));
  clock.advance(1.0);
  dev = opener.open(unused);
  ASSERT_TRUE(dev);
  EXPECT_EQ(dev->read(buf, 0.0).status, ReadStatus::kTimeout);
  clock.advance(0.5);
  ASSERT_EQ(dev->read(buf, 0.0).status, ReadStatus::kReport);
  EXPECT_EQ(buf[0], 0x03);
}

TEST(RecordedDevice, LoopRepeatsEveryDuration) {
  ManualClock clock;
  RecordedOpener opener(parse_recording("embody-hidrec 1\n0 01\n0.5 02\n1 end\n", "r"), clock, 0.0,
                        true);
  Profile unused;
  auto dev = opener.open(unused);
  std::array<std::uint8_t, 8> buf{};
  std::vector<int> seen;
  for (int i = 0; i < 6; ++i) {
    ASSERT_EQ(dev->read(buf, 2.0).status, ReadStatus::kReport);
    seen.push_back(buf[0]);
  }
  EXPECT_EQ(seen, (std::vector<int>{1, 2, 1, 2, 1, 2}));
  EXPECT_NEAR(clock.now_s(), 2.5, 1e-3);
}

}  // namespace
}  // namespace embody::hid_bridge
