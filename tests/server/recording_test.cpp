// The recording format (server/sim/recording.h): what a join record keeps, and what a reader
// accepts from files written before a field existed or damaged since.
#include "sim/recording.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <map>
#include <vector>

#include "embody/motion_db/capture_database.h"
#include "sim/hub.h"

namespace embody::server {
namespace {

proto::PoseMessage standing(std::uint32_t seq) {
  proto::PoseMessage p;
  p.seq = seq;
  p.client_time_s = seq / 60.0;
  p.valid_mask = 0b111;
  p.devices[0].position_ws = {0.f, 1.65f, 0.f};
  p.devices[1].position_ws = {-0.25f, 1.0f, -0.15f};
  p.devices[2].position_ws = {0.25f, 1.0f, -0.15f};
  return p;
}

std::filesystem::path fresh_dir(const std::string& name) {
  const auto dir =
      std::filesystem::temp_directory_path() / (name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// A one-thread hub recording into `dir`.
HubOptions recording_into(const std::filesystem::path& dir) {
  HubOptions options;
  options.solve_threads = 1;
  options.record_dir = dir.string();
  return options;
}

// The files a recording hub wrote into `dir`.
std::vector<std::filesystem::path> files_in(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    files.push_back(e.path());
  return files;
}

// A pose at x walking forward (-Z) at 0.12 m/s, controllers at the sides.
proto::PoseMessage walking(std::uint32_t seq, float x) {
  proto::PoseMessage p = standing(seq);
  for (auto& device : p.devices)
    device.position_ws.x += x;
  for (auto& device : p.devices)
    device.position_ws.z -= 0.002f * static_cast<float>(seq);
  return p;
}

std::map<std::uint16_t, RecordEvent> joins_in(const std::string& path) {
  RecordReader reader;
  std::string error;
  EXPECT_TRUE(reader.open(path, error)) << error;
  std::map<std::uint16_t, RecordEvent> joins;
  RecordEvent e;
  while (reader.next(e)) {
    if (e.kind == RecordKind::kJoin)
      joins[e.avatar_id] = e;
  }
  return joins;
}

// Little-endian bytes of a hand-made file, as RecordWriter lays them out.
struct Bytes {
  std::vector<std::uint8_t> v;
  void u8(std::uint8_t x) { v.push_back(x); }
  void u16(std::uint16_t x) {
    u8(static_cast<std::uint8_t>(x));
    u8(static_cast<std::uint8_t>(x >> 8));
  }
  void u32(std::uint32_t x) {
    for (int i = 0; i < 4; ++i)
      u8(static_cast<std::uint8_t>(x >> (8 * i)));
  }
  void u64(std::uint64_t x) {
    for (int i = 0; i < 8; ++i)
      u8(static_cast<std::uint8_t>(x >> (8 * i)));
  }
  void f32(float x) {
    std::uint32_t u = 0;
    std::memcpy(&u, &x, sizeof u);
    u32(u);
  }
  void str(std::string_view s) { v.insert(v.end(), s.begin(), s.end()); }
  bool write_to(const std::string& path) const {
    std::FILE* out = std::fopen(path.c_str(), "wb");
    if (out == nullptr)
      return false;
    const bool whole = std::fwrite(v.data(), 1, v.size(), out) == v.size();
    return std::fclose(out) == 0 && whole;
  }
  void avatar(std::string_view s) {
    u16(static_cast<std::uint16_t>(s.size()));
    str(s);
  }
  void join_head(std::uint16_t id, std::string_view name, std::uint8_t bits, float height) {
    u8(static_cast<std::uint8_t>(RecordKind::kJoin));
    u64(0);  // tick
    u16(id);
    u16(static_cast<std::uint16_t>(name.size()));
    str(name);
    u8(0);  // sex
    f32(70.f);
    u8(bits);
    f32(height);
  }
};

// The join's display-only model travels with the room's input: recorded with the join, read back
// by the replay for its own join (its frames still bit-identical), absent where the join named
// none.
TEST(Recording, TheJoinsAvatarIsRecordedAndReadBackForTheReplay) {
  const auto dir = fresh_dir("embody-recording-avatar-test");
  const std::string url = "https://models.example/ana.vrm";
  std::uint16_t ana = 0, bob = 0;
  {
    Metrics metrics;
    HubOptions options = recording_into(dir);
    Hub hub(options, metrics);
    std::shared_ptr<AvatarSlot> a, b;
    proto::BodyProfile tall;
    tall.height_m = 1.9f;
    ASSERT_EQ(hub.join({"rec", "ana", {}, url}, {}, a), JoinError::kNone);
    ASSERT_EQ(hub.join({"rec", "bob", tall}, {}, b), JoinError::kNone);
    ana = a->avatar_id();
    bob = b->avatar_id();
    for (std::uint32_t t = 0; t < 30; ++t) {
      a->post(standing(t + 1));
      b->post(standing(t + 1));
      hub.run_tick(t);
    }
    hub.stop();
  }
  const std::vector<std::filesystem::path> files = files_in(dir);
  ASSERT_EQ(files.size(), 1u);

  auto joins = joins_in(files[0].string());
  ASSERT_EQ(joins.size(), 2u);
  EXPECT_EQ(joins[ana].name, "ana");
  EXPECT_EQ(joins[ana].avatar, url);
  EXPECT_FALSE(joins[ana].profile.height_m.has_value());
  EXPECT_EQ(joins[bob].avatar, std::nullopt);
  EXPECT_EQ(joins[bob].profile.height_m, 1.9f);

  const ReplayResult r = replay_recording(files[0].string(), "");
  EXPECT_TRUE(r.error.empty()) << r.error;
  EXPECT_EQ(r.frames, 30u);
  EXPECT_EQ(r.mismatches, 0u);
  std::filesystem::remove_all(dir);
}

// Files written before the avatar bit hold 0 or 1 in the join's presence byte: they read as they
// did. An avatar a damaged file holds that the join codec would refuse is dropped, the join kept.
TEST(Recording, OlderJoinRecordsReadTheSameAndADamagedAvatarIsDropped) {
  const auto dir = fresh_dir("embody-recording-format-test");
  Bytes f;
  f.str("EMBREC01");
  f.u32(60);
  f.u16(3);
  f.str("old");
  f.join_head(1, "no-height", 0, 0.f);
  f.join_head(2, "height", 1, 1.75f);
  f.join_head(3, "control", 3, 1.6f);
  f.avatar("bad\x01");
  f.join_head(4, "utf8", 2, 0.f);
  f.avatar("\xc0\xaf");  // an overlong '/'
  f.join_head(5, "ok", 2, 0.f);
  f.avatar("mannequin");  // read in step after the dropped ones
  const std::string path = (dir / "old.embrec").string();
  ASSERT_TRUE(f.write_to(path));
  auto joins = joins_in(path);
  ASSERT_EQ(joins.size(), 5u);
  EXPECT_FALSE(joins[1].profile.height_m.has_value());
  EXPECT_EQ(joins[1].avatar, std::nullopt);
  EXPECT_EQ(joins[2].profile.height_m, 1.75f);
  EXPECT_EQ(joins[2].avatar, std::nullopt);
  EXPECT_EQ(joins[3].name, "control");
  EXPECT_EQ(joins[3].profile.height_m, 1.6f);
  EXPECT_EQ(joins[3].avatar, std::nullopt);
  EXPECT_EQ(joins[4].avatar, std::nullopt);
  EXPECT_EQ(joins[5].avatar, "mannequin");
  std::filesystem::remove_all(dir);
}

// A join whose name the join codec would refuse (not UTF-8) ends what can be read of the file: a
// damaged recording is not trusted more than a client, whose join with that name never reaches
// the hub.
TEST(Recording, AJoinNameThatIsNotUtf8EndsTheReadableFileAndTheReplayStopsThere) {
  const auto dir = fresh_dir("embody-recording-name-test");
  Bytes f;
  f.str("EMBREC01");
  f.u32(60);
  f.u16(4);
  f.str("room");
  f.join_head(1, "first", 0, 0.f);
  f.join_head(2, "\xff\xfe", 0, 0.f);
  f.u8(static_cast<std::uint8_t>(RecordKind::kFrame));  // a tick after it
  f.u64(1);
  f.u32(0);
  f.u64(0);
  f.join_head(3, "after", 0, 0.f);
  const std::string path = (dir / "name.embrec").string();
  ASSERT_TRUE(f.write_to(path));
  const auto joins = joins_in(path);
  ASSERT_EQ(joins.size(), 1u);
  EXPECT_EQ(joins.begin()->second.name, "first");
  const ReplayResult replayed = replay_recording(path, "");
  EXPECT_EQ(replayed.error, "");
  EXPECT_EQ(replayed.ticks, 0u);
  std::filesystem::remove_all(dir);
}

// A header whose room no server could have written (not an identifier) is not a recording.
TEST(Recording, AHeaderWithARoomThatIsNotAnIdentifierIsRefused) {
  const auto dir = fresh_dir("embody-recording-room-test");
  Bytes f;
  f.str("EMBREC01");
  f.u32(60);
  f.u16(3);
  f.str("a b");
  const std::string path = (dir / "room.embrec").string();
  ASSERT_TRUE(f.write_to(path));
  RecordReader reader;
  std::string error;
  EXPECT_FALSE(reader.open(path, error));
  EXPECT_NE(error.find("bad header"), std::string::npos) << error;
  std::filesystem::remove_all(dir);
}

TEST(Recording, ARecordedRoomReplaysToBitIdenticalFrames) {
  const auto dir = fresh_dir("embody-recording-test");
  {
    Metrics metrics;
    HubOptions options = recording_into(dir);
    Hub hub(options, metrics);
    std::shared_ptr<AvatarSlot> a, b;
    hub.join({"rec", "a", {}}, {}, a);
    for (std::uint32_t t = 0; t < 200; ++t) {
      if (t == 50)
        hub.join({"rec", "b", {}}, {}, b);
      if (t == 100)
        hub.calibrate(a, proto::CalibrateMessage{std::nullopt, 90.f, std::nullopt});
      if (t == 60) {
        // b wears a humanoid of its own: the recording must carry it for the frames to match.
        proto::CalibrateMessage shaped;
        shaped.proportions =
            proto::Proportions{0.93f, 0.865f, 0.82f, 0.815f, 0.52f, 0.28f, 0.04f, 0.25f,
                               0.2f,  0.22f,  0.15f, 0.11f,  0.15f, 0.05f, 0.4f,  0.35f};
        hub.calibrate(b, shaped);
      }
      if (t == 150)
        hub.leave(b);
      if (t % 2 == 0)
        a->post(walking(t + 1, 0.f));
      if (b && t > 50 && t < 150)
        b->post(walking(t + 1, 1.f));
      hub.run_tick(t);
    }
    hub.stop();
  }
  const std::vector<std::filesystem::path> files = files_in(dir);
  ASSERT_EQ(files.size(), 1u);
  const ReplayResult r = replay_recording(files[0].string(), "");
  EXPECT_TRUE(r.error.empty()) << r.error;
  EXPECT_EQ(r.ticks, 200u);
  EXPECT_EQ(r.frames, 200u);
  EXPECT_EQ(r.mismatches, 0u);
  std::filesystem::remove_all(dir);
}

// A room recorded with the match gait: its frames come back bit for bit only when the replay has
// the same database, so the recording really ran the match gait (and the replay can check it).
TEST(Recording, AMatchGaitRoomReplaysWithTheSameDatabaseOnly) {
  const core::MotionDatabaseStorage storage =
      motion_db::build_motion_database({EMBODY_MOCAP_DIR}, {}, 60.0);
  const core::MotionDatabase db = storage.view();
  ASSERT_TRUE(core::valid(db));
  const auto dir = fresh_dir("embody-match-recording-test");
  {
    Metrics metrics;
    HubOptions options = recording_into(dir);
    options.motion_database = &db;
    Hub hub(options, metrics);
    EXPECT_NE(hub.rooms_json().find("\"gait\":\"match\""), std::string::npos);
    std::shared_ptr<AvatarSlot> a;
    hub.join({"rec", "a", {}}, {}, a);
    for (std::uint32_t t = 0; t < 240; ++t) {
      a->post(walking(t + 1, 0.f));  // walks forward 0.12 m/s
      hub.run_tick(t);
    }
    hub.stop();
  }
  const std::vector<std::filesystem::path> files = files_in(dir);
  ASSERT_EQ(files.size(), 1u);
  const ReplayResult same = replay_recording(files[0].string(), "", false, &db);
  EXPECT_TRUE(same.error.empty()) << same.error;
  EXPECT_EQ(same.frames, 240u);
  EXPECT_EQ(same.mismatches, 0u);
  const ReplayResult rules = replay_recording(files[0].string(), "");
  EXPECT_GT(rules.mismatches, 0u);  // the rule gait solves other legs
  std::filesystem::remove_all(dir);
  Metrics metrics;
  EXPECT_NE(Hub(HubOptions{}, metrics).rooms_json().find("\"gait\":\"rules\""), std::string::npos);
}

}  // namespace
}  // namespace embody::server
