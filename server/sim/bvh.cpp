#include "sim/bvh.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <glm/gtc/quaternion.hpp>

namespace embody::server {
namespace {

struct BvhJoint {
  std::string name;
  int parent = -1;
  glm::vec3 offset{0.f};
  std::vector<std::string> channels;
  int channel_base = 0;
};

glm::quat axis_rotation(char axis, float degrees) {
  const float r = glm::radians(degrees);
  const glm::vec3 a = axis == 'X'   ? glm::vec3(1, 0, 0)
                      : axis == 'Y' ? glm::vec3(0, 1, 0)
                                    : glm::vec3(0, 0, 1);
  return glm::angleAxis(r, a);
}

int find_joint(const std::vector<BvhJoint>& joints, std::initializer_list<const char*> names) {
  for (const char* n : names) {
    for (std::size_t i = 0; i < joints.size(); ++i) {
      if (joints[i].name == n)
        return static_cast<int>(i);
    }
  }
  return -1;
}

}  // namespace

bool load_tracked_clip(const std::string& path, TrackedClip& out, std::string& error) {
  std::ifstream in(path);
  if (!in) {
    error = "cannot open " + path;
    return false;
  }
  std::vector<BvhJoint> joints;
  std::vector<int> stack;
  int channel_count = 0;
  std::string tok;
  bool in_end_site = false;
  int end_depth = 0;
  while (in >> tok) {
    if (tok == "ROOT" || tok == "JOINT") {
      BvhJoint j;
      in >> j.name;
      j.parent = stack.empty() ? -1 : stack.back();
      joints.push_back(j);
    } else if (tok == "End") {
      in >> tok;  // Site
      in_end_site = true;
      end_depth = 0;
    } else if (tok == "{") {
      if (in_end_site) {
        ++end_depth;
      } else {
        stack.push_back(static_cast<int>(joints.size()) - 1);
      }
    } else if (tok == "}") {
      if (in_end_site) {
        if (--end_depth == 0)
          in_end_site = false;
      } else if (!stack.empty()) {
        stack.pop_back();
      }
    } else if (tok == "OFFSET") {
      glm::vec3 o;
      in >> o.x >> o.y >> o.z;
      if (!in_end_site && !joints.empty())
        joints.back().offset = o;
    } else if (tok == "CHANNELS") {
      int n = 0;
      in >> n;
      auto& j = joints.back();
      j.channel_base = channel_count;
      for (int i = 0; i < n; ++i) {
        in >> tok;
        j.channels.push_back(tok);
      }
      channel_count += n;
    } else if (tok == "MOTION") {
      break;
    }
  }
  int frames = 0;
  double frame_time = 1.0 / 60.0;
  in >> tok;  // Frames:
  in >> frames;
  in >> tok >> tok;  // Frame Time:
  in >> frame_time;
  if (joints.empty() || frames < 3 || !(frame_time > 0.0)) {
    error = path + ": not a usable BVH";
    return false;
  }
  const int head = find_joint(joints, {"CC_Base_Head", "Head"});
  const int left = find_joint(joints, {"CC_Base_L_Hand", "LeftWrist", "LeftHand"});
  const int right = find_joint(joints, {"CC_Base_R_Hand", "RightWrist", "RightHand"});
  if (head < 0 || left < 0 || right < 0) {
    error = path + ": no head or wrist joints";
    return false;
  }
  std::vector<float> values(static_cast<std::size_t>(channel_count));
  std::vector<glm::vec3> pos(joints.size());
  std::vector<glm::quat> rot(joints.size());
  std::vector<TrackedSample> samples;
  std::vector<glm::vec3> roots;
  float min_y = 1e9f;
  for (int f = 0; f < frames; ++f) {
    for (auto& v : values)
      in >> v;
    if (!in) {
      error = path + ": truncated motion";
      return false;
    }
    for (std::size_t i = 0; i < joints.size(); ++i) {
      const auto& j = joints[i];
      glm::vec3 t = j.offset;
      glm::quat q(1.f, 0.f, 0.f, 0.f);
      for (std::size_t c = 0; c < j.channels.size(); ++c) {
        const float v = values[static_cast<std::size_t>(j.channel_base) + c];
        const std::string& ch = j.channels[c];
        if (ch == "Xposition")
          t.x = v;
        else if (ch == "Yposition")
          t.y = v;
        else if (ch == "Zposition")
          t.z = v;
        else
          q = q * axis_rotation(ch[0], v);  // channel order: R = R1 · R2 · R3
      }
      if (j.parent < 0) {
        pos[i] = t;
        rot[i] = q;
      } else {
        const auto p = static_cast<std::size_t>(j.parent);
        pos[i] = pos[p] + rot[p] * t;
        rot[i] = rot[p] * q;
      }
    }
    if (f == 0)
      continue;  // the cc_* clips start with a T-pose
    for (const auto& p : pos)
      min_y = std::min(min_y, p.y);
    TrackedSample s;
    const int idx[3] = {head, left, right};
    for (int d = 0; d < 3; ++d) {
      s.position_ws[d] = pos[static_cast<std::size_t>(idx[d])];
      s.orientation_ws[d] = rot[static_cast<std::size_t>(idx[d])];
    }
    samples.push_back(s);
    roots.push_back(pos[0]);
  }
  // Units: a standing head is 1.4–2 m high; in centimetres it reads 140–200.
  float head_height = 0.f;
  for (const auto& s : samples)
    head_height = std::max(head_height, s.position_ws[0].y - min_y);
  const float scale = head_height > 10.f ? 0.01f : 1.f;
  glm::vec3 centre(0.f);
  for (const auto& r : roots)
    centre += r;
  centre /= static_cast<float>(roots.size());
  centre.y = min_y;
  // BVH rest poses face +Z; an HMD with identity orientation looks down -Z: turn it 180° about +Y.
  const glm::quat flip = glm::angleAxis(glm::pi<float>(), glm::vec3(0, 1, 0));
  for (auto& s : samples) {
    for (int d = 0; d < 3; ++d) {
      s.position_ws[d] = (s.position_ws[d] - centre) * scale;
      s.orientation_ws[d] = glm::normalize(s.orientation_ws[d] * flip);
    }
    // Eyes sit about 9 cm in front of and 7 cm above the head joint.
    s.position_ws[0] += s.orientation_ws[0] * glm::vec3(0.f, 0.07f, -0.09f);
  }
  out.name = path.substr(path.find_last_of('/') + 1);
  out.frame_time_s = frame_time;
  out.samples = std::move(samples);
  return true;
}

}  // namespace embody::server
