// End to end: the real embody-hid-bridge binary plays recorded HID reports (the DIY 3-point
// profile) into a real embody-server on 127.0.0.1; an observer client in the same room decodes the
// frames (embody_proto, through the client library) and checks that the bridge's avatar has its
// head and hands where the reports put them, within the frame's quantisation error. Then the server
// is restarted on the same port and the bridge's avatar must come back by itself.
//
// What is compared. A frame carries the hips position and LOCAL joint rotations
// (docs/protocol.md); positions come from composing them with the skeleton's rest offsets (the
// welcome / avatar_updated message): p_child = p_parent + R_parent * rest_child, R_child = R_parent
// * r_child. The solver (core/body_solver) puts:
//   - the eyes on the HMD: head joint = p_hmd - R_head * eyes, with R_head = q_hmd * (180 degrees
//     about +Y) (docs/conventions.md, "The 180° yaw") and `eyes` the avatar's eye offset from the
//     avatar_updated message (protocol.md §4: the headset's point relative to the head joint);
//   - the wrists at the controllers' grip points: wrist = p_c + q_c * (0, 0, 0.07)
//   (grip_to_wrist_m)
//     when the arm can reach it, which the recorded hands can.
// Error bound per joint: 1 mm for the hips, plus, for every link k on the path from the hips,
// |rest_k| times the angle error of its parent's world rotation, which is at most
// (depth + 1) * 0.4 degrees (protocol.md's smallest-three bound per local rotation).
#include <gtest/gtest.h>

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "embody/client/client.h"
#include "embody/proto/wire.h"
#include "hid_bridge_test_util.h"
#include "server_process.h"

namespace embody::hid_bridge {
namespace {

using namespace std::chrono_literals;
using test::to_glm;

constexpr float kQuantRad = 0.4f * 3.14159265f / 180.f;  // per local rotation
constexpr float kRootQuantM = 0.001f;
const glm::quat kYawPi{0.f, 0.f, 1.f, 0.f};  // (w, x, y, z)

// Runs embody-hid-bridge; SIGTERM (then SIGKILL) on destruction.
class BridgeProcess {
 public:
  explicit BridgeProcess(const std::string& url) {
    std::vector<std::string> args = {EMBODY_HID_BRIDGE_BINARY,
                                     "--device",
                                     "embody-diy-3point=" + test::data_path("diy_standing.hidrec"),
                                     "--loop",
                                     "--url",
                                     url,
                                     "--room",
                                     "hid-e2e",
                                     "--name",
                                     "hid-bridge-e2e",
                                     "--height",
                                     "1.75",
                                     "--rate",
                                     "60",
                                     "--duration",
                                     "60"};
    std::vector<char*> argv;
    for (auto& a : args)
      argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, argv[0], nullptr, nullptr, argv.data(), environ) != 0)
      pid_ = -1;
  }
  ~BridgeProcess() {
    if (pid_ <= 0)
      return;
    ::kill(pid_, SIGTERM);
    int status = 0;
    const auto deadline = std::chrono::steady_clock::now() + 3s;
    while (waitpid(pid_, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() > deadline) {
        ::kill(pid_, SIGKILL);
        waitpid(pid_, &status, 0);
        break;
      }
      std::this_thread::sleep_for(10ms);
    }
  }
  bool started() const { return pid_ > 0; }

 private:
  pid_t pid_ = -1;
};

struct WorldJoint {
  glm::vec3 position{0.f};
  glm::quat rotation{1.f, 0.f, 0.f, 0.f};
};

std::array<WorldJoint, proto::kJointCount> compose(const proto::AvatarState& s,
                                                   const proto::Skeleton& skeleton) {
  std::array<WorldJoint, proto::kJointCount> w{};
  w[0] = {to_glm(s.root_position_ws), to_glm(s.rotations_ls[0])};
  for (std::size_t i = 1; i < proto::kJointCount; ++i) {
    const WorldJoint& parent = w[static_cast<std::size_t>(proto::kJointParents[i])];
    w[i].rotation = parent.rotation * to_glm(s.rotations_ls[i]);
    w[i].position = parent.position + parent.rotation * to_glm(skeleton.rest_offsets_ls[i]);
  }
  return w;
}

int depth(std::size_t joint) {
  int d = 0;
  for (int j = proto::kJointParents[joint]; j >= 0; j = proto::kJointParents[j])
    ++d;
  return d;
}

float position_bound(std::size_t joint, const proto::Skeleton& skeleton) {
  float bound = kRootQuantM;
  for (std::size_t k = joint; k != 0; k = static_cast<std::size_t>(proto::kJointParents[k])) {
    const auto parent = static_cast<std::size_t>(proto::kJointParents[k]);
    bound += static_cast<float>(depth(parent) + 1) * kQuantRad *
             glm::length(to_glm(skeleton.rest_offsets_ls[k]));
  }
  return bound;
}

float rotation_bound(std::size_t joint) {
  return static_cast<float>(depth(joint) + 1) * kQuantRad;
}

float angle_between(const glm::quat& a, const glm::quat& b) {
  const double d = std::min(1.0, std::abs(static_cast<double>(glm::dot(a, b))));
  return static_cast<float>(2.0 * std::acos(d));
}

// Hand frame from the grip frame, as the solver maps them (columns: the hand's X, Y, Z axes).
glm::quat hand_from_grip(bool left) {
  return left ? glm::quat_cast(glm::mat3(glm::vec3(0.f, 0.f, -1.f), glm::vec3(-1.f, 0.f, 0.f),
                                         glm::vec3(0.f, 1.f, 0.f)))
              : glm::quat_cast(glm::mat3(glm::vec3(0.f, 0.f, 1.f), glm::vec3(1.f, 0.f, 0.f),
                                         glm::vec3(0.f, 1.f, 0.f)));
}

// Observes the room and waits for a settled frame of the bridge's avatar.
class Observer {
 public:
  explicit Observer(const std::string& url) {
    client::ClientOptions o;
    o.url = url;
    o.room = "hid-e2e";
    o.name = "observer";
    o.backoff.initial = 100ms;
    o.backoff.max = 500ms;
    client_ = std::make_unique<client::Client>(o);
    client_->start();
  }
  ~Observer() { client_->stop(); }

  // The bridge avatar's frame once it has been calibrated (avatar_updated) and `settle` has passed
  // with poses applied; nullopt at the deadline.
  std::optional<std::pair<proto::AvatarState, proto::AvatarInfo>> settled_frame(
      std::chrono::steady_clock::duration settle, std::chrono::steady_clock::duration timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    std::optional<std::chrono::steady_clock::time_point> calibrated_at;
    calibrated_ = false;
    while (std::chrono::steady_clock::now() < deadline) {
      std::vector<client::Event> events;
      client_->poll(events);
      for (const client::Event& e : events) {
        if (const auto* w = std::get_if<proto::WelcomeMessage>(&e)) {
          bridge_id_.reset();
          for (const auto& a : w->avatars)
            learn(a);
        } else if (const auto* j = std::get_if<proto::AvatarJoinedMessage>(&e)) {
          learn(j->avatar);
        } else if (const auto* u = std::get_if<proto::AvatarUpdatedMessage>(&e)) {
          learn(u->avatar);
          if (u->avatar.name == "hid-bridge-e2e") {
            calibrated_ = true;
            calibrated_at = std::chrono::steady_clock::now();
          }
        } else if (const auto* f = std::get_if<client::FrameReceived>(&e)) {
          if (bridge_id_ && !calibrated_at) {
            // The bridge may have rejoined (and been calibrated) before this observer did, so its
            // avatar_updated went by unseen: an avatar is in frames only once calibrated (protocol
            // §1), so its first frame counts as the calibration.
            for (const proto::AvatarState& s : f->frame.avatars) {
              if (s.avatar_id == *bridge_id_ && s.last_seq > 0) {
                calibrated_at = std::chrono::steady_clock::now();
              }
            }
          }
          if (!bridge_id_ || !calibrated_at ||
              std::chrono::steady_clock::now() - *calibrated_at < settle) {
            continue;
          }
          for (const proto::AvatarState& s : f->frame.avatars) {
            if (s.avatar_id == *bridge_id_ && s.last_seq > 0) {
              return std::make_pair(s, avatars_[s.avatar_id]);
            }
          }
        }
      }
      std::this_thread::sleep_for(5ms);
    }
    return std::nullopt;
  }

 private:
  void learn(const proto::AvatarInfo& a) {
    avatars_[a.id] = a;
    if (a.name == "hid-bridge-e2e")
      bridge_id_ = a.id;
  }

  std::unique_ptr<client::Client> client_;
  std::map<std::uint16_t, proto::AvatarInfo> avatars_;
  std::optional<std::uint16_t> bridge_id_;
  bool calibrated_ = false;
};

void expect_body_matches_reports(const proto::AvatarState& state, const proto::AvatarInfo& info) {
  const proto::Skeleton& skeleton = info.skeleton;
  const auto w = compose(state, skeleton);
  constexpr std::size_t kHead = 5, kLeftHand = 9, kRightHand = 13;

  // The server says where the eyes are on this avatar (a calibrated avatar always has them).
  ASSERT_TRUE(info.eyes.has_value()) << "avatar_updated without eyes";
  const glm::quat head_rot = test::kHmdOrientation * kYawPi;
  const glm::vec3 head = test::kHmdPosition - head_rot * to_glm(*info.eyes);
  const float head_err = glm::length(w[kHead].position - head);
  EXPECT_LE(head_err, position_bound(kHead, skeleton)) << "head position error (m)";
  EXPECT_LE(angle_between(w[kHead].rotation, head_rot), rotation_bound(kHead));

  const glm::vec3 left = test::kLeftPosition + test::kLeftOrientation * glm::vec3(0.f, 0.f, 0.07f);
  const glm::vec3 right =
      test::kRightPosition + test::kRightOrientation * glm::vec3(0.f, 0.f, 0.07f);
  const float left_err = glm::length(w[kLeftHand].position - left);
  const float right_err = glm::length(w[kRightHand].position - right);
  EXPECT_LE(left_err, position_bound(kLeftHand, skeleton)) << "left hand position error (m)";
  EXPECT_LE(right_err, position_bound(kRightHand, skeleton)) << "right hand position error (m)";
  EXPECT_LE(angle_between(w[kLeftHand].rotation, test::kLeftOrientation * hand_from_grip(true)),
            rotation_bound(kLeftHand));
  EXPECT_LE(angle_between(w[kRightHand].rotation, test::kRightOrientation * hand_from_grip(false)),
            rotation_bound(kRightHand));
  std::printf(
      "[ e2e      ] head %.1f mm (bound %.1f), left hand %.1f mm (bound %.1f), right hand %.1f mm "
      "(bound %.1f); head rotation %.2f deg, hands %.2f / %.2f deg\n",
      1000.0 * head_err, 1000.0 * position_bound(kHead, skeleton), 1000.0 * left_err,
      1000.0 * position_bound(kLeftHand, skeleton), 1000.0 * right_err,
      1000.0 * position_bound(kRightHand, skeleton),
      glm::degrees(angle_between(w[kHead].rotation, head_rot)),
      glm::degrees(
          angle_between(w[kLeftHand].rotation, test::kLeftOrientation * hand_from_grip(true))),
      glm::degrees(
          angle_between(w[kRightHand].rotation, test::kRightOrientation * hand_from_grip(false))));
}

TEST(HidBridgeEndToEnd, RecordedReportsPutTheAvatarsHeadAndHandsWhereTheReportsSay) {
  embody::test::ServerProcess server;
  ASSERT_TRUE(server.started()) << "embody-server did not start";
  const std::uint16_t port = server.port();
  BridgeProcess bridge(server.url());
  ASSERT_TRUE(bridge.started());
  Observer observer(server.url());

  auto frame = observer.settled_frame(3s, 30s);
  ASSERT_TRUE(frame) << "no settled frame of the bridge's avatar";
  expect_body_matches_reports(frame->first, frame->second);

  // The server restarts on the same port: the bridge's client library reconnects and rejoins, the
  // server calibrates the new avatar from the HMD again, and the body is back where it was.
  server.stop();
  std::this_thread::sleep_for(300ms);
  embody::test::ServerProcess restarted(port);
  ASSERT_TRUE(restarted.started()) << "embody-server did not restart on port " << port;
  frame = observer.settled_frame(3s, 30s);
  ASSERT_TRUE(frame) << "the bridge's avatar did not come back after the server restart";
  expect_body_matches_reports(frame->first, frame->second);
}

}  // namespace
}  // namespace embody::hid_bridge
