#include "embody/mocap/bvh.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <istream>
#include <numbers>
#include <sstream>

namespace embody::mocap {
namespace {

struct Token {
  std::string_view text;
  std::size_t line = 0;
};

// Splits into whitespace-separated tokens, remembering each token's line for error messages.
std::vector<Token> tokenize(std::string_view text) {
  std::vector<Token> tokens;
  std::size_t line = 1;
  std::size_t i = 0;
  while (i < text.size()) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      ++i;
    } else if (c == ' ' || c == '\t' || c == '\r') {
      ++i;
    } else {
      const std::size_t start = i;
      while (i < text.size() && text[i] != ' ' && text[i] != '\t' && text[i] != '\r' &&
             text[i] != '\n') {
        ++i;
      }
      tokens.push_back({text.substr(start, i - start), line});
    }
  }
  return tokens;
}

class Parser {
 public:
  Parser(std::vector<Token> tokens, std::string source)
      : tokens_(std::move(tokens)), source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& what) const {
    const std::size_t line = pos_ < tokens_.size() ? tokens_[pos_].line
                             : tokens_.empty()     ? 1
                                                   : tokens_.back().line;
    throw BvhError(source_ + ":" + std::to_string(line) + ": " + what);
  }
  bool done() const { return pos_ >= tokens_.size(); }
  std::string_view peek() const { return done() ? std::string_view{} : tokens_[pos_].text; }
  std::string_view next(const char* expected_what) {
    if (done()) {
      fail(std::string("unexpected end of file, expected ") + expected_what);
    }
    return tokens_[pos_++].text;
  }
  void expect(std::string_view word) {
    const std::string_view got = next(std::string(word).c_str());
    if (got != word) {
      --pos_;
      fail("expected '" + std::string(word) + "', found '" + std::string(got) + "'");
    }
  }
  double number(const char* what) {
    const std::string_view t = next(what);
    double value = 0.0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
    if (ec != std::errc{} || end != t.data() + t.size() || !std::isfinite(value)) {
      --pos_;
      fail(std::string("expected a number for ") + what + ", found '" + std::string(t) + "'");
    }
    return value;
  }
  std::size_t count(const char* what) {
    const double v = number(what);
    if (v < 0.0 || v != std::floor(v) || v > 1e9) {
      --pos_;
      fail(std::string("expected a non-negative integer for ") + what);
    }
    return static_cast<std::size_t>(v);
  }

  BvhClip parse() {
    BvhClip clip;
    expect("HIERARCHY");
    const std::string_view root = next("ROOT");
    if (root != "ROOT") {
      --pos_;
      fail("expected 'ROOT', found '" + std::string(root) + "'");
    }
    parse_joint(clip, -1, false);
    if (peek() == "ROOT") {
      fail("more than one ROOT is not supported");
    }
    expect("MOTION");
    expect("Frames:");
    clip.frame_count = count("the frame count");
    expect("Frame");
    expect("Time:");
    clip.frame_time_s = number("the frame time");
    if (!(clip.frame_time_s > 0.0)) {
      --pos_;
      fail("the frame time must be positive");
    }
    clip.motion.reserve(clip.frame_count * clip.channel_count);
    for (std::size_t f = 0; f < clip.frame_count; ++f) {
      for (std::size_t c = 0; c < clip.channel_count; ++c) {
        if (done()) {
          fail("motion data ends in frame " + std::to_string(f) + " of " +
               std::to_string(clip.frame_count) + " (channel " + std::to_string(c) + " of " +
               std::to_string(clip.channel_count) + ")");
        }
        clip.motion.push_back(number("a channel value"));
      }
    }
    if (!done()) {
      fail("more motion values than Frames: " + std::to_string(clip.frame_count) + " × " +
           std::to_string(clip.channel_count) + " channels");
    }
    return clip;
  }

 private:
  void parse_joint(BvhClip& clip, int parent, bool end_site) {
    BvhJoint joint;
    joint.parent = parent;
    joint.end_site = end_site;
    if (end_site) {
      expect("Site");
      joint.name = clip.joints[static_cast<std::size_t>(parent)].name + "_End";
    } else {
      joint.name = std::string(next("a joint name"));
      if (joint.name == "{") {
        --pos_;
        fail("a joint needs a name");
      }
    }
    expect("{");
    expect("OFFSET");
    joint.offset.x = number("OFFSET x");
    joint.offset.y = number("OFFSET y");
    joint.offset.z = number("OFFSET z");
    if (!end_site) {
      expect("CHANNELS");
      const std::size_t n = count("the channel count");
      if (n > 6) {
        --pos_;
        fail("a joint has at most 6 channels");
      }
      for (std::size_t i = 0; i < n; ++i) {
        const std::string_view c = next("a channel name");
        if (c == "Xposition") {
          joint.channels.push_back(Channel::kXposition);
        } else if (c == "Yposition") {
          joint.channels.push_back(Channel::kYposition);
        } else if (c == "Zposition") {
          joint.channels.push_back(Channel::kZposition);
        } else if (c == "Xrotation") {
          joint.channels.push_back(Channel::kXrotation);
        } else if (c == "Yrotation") {
          joint.channels.push_back(Channel::kYrotation);
        } else if (c == "Zrotation") {
          joint.channels.push_back(Channel::kZrotation);
        } else {
          --pos_;
          fail("unknown channel '" + std::string(c) + "'");
        }
      }
      joint.first_channel = clip.channel_count;
      clip.channel_count += n;
    }
    const int index = static_cast<int>(clip.joints.size());
    clip.joints.push_back(std::move(joint));
    for (;;) {
      const std::string_view word = next("'}'");
      if (word == "}") {
        return;
      }
      if (end_site) {
        --pos_;
        fail("an End Site has no children");
      }
      if (word == "JOINT") {
        parse_joint(clip, index, false);
      } else if (word == "End") {
        parse_joint(clip, index, true);
      } else {
        --pos_;
        fail("expected JOINT, End Site or '}', found '" + std::string(word) + "'");
      }
    }
  }

  std::vector<Token> tokens_;
  std::string source_;
  std::size_t pos_ = 0;
};

glm::dmat3 axis_rotation(Channel c, double degrees) {
  const double r = degrees * std::numbers::pi / 180.0;
  const double s = std::sin(r);
  const double k = std::cos(r);
  // glm matrices are column-major: dmat3(col0, col1, col2).
  switch (c) {
    case Channel::kXrotation:
      return glm::dmat3({1, 0, 0}, {0, k, s}, {0, -s, k});
    case Channel::kYrotation:
      return glm::dmat3({k, 0, -s}, {0, 1, 0}, {s, 0, k});
    case Channel::kZrotation:
      return glm::dmat3({k, s, 0}, {-s, k, 0}, {0, 0, 1});
    default:
      return glm::dmat3(1.0);
  }
}

}  // namespace

int BvhClip::find(std::string_view name) const {
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == name) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

void BvhClip::drop_leading_frames(std::size_t n) {
  n = std::min(n, frame_count);
  motion.erase(motion.begin(), motion.begin() + static_cast<std::ptrdiff_t>(n * channel_count));
  frame_count -= n;
}

BvhClip parse_bvh(std::string_view text, const std::string& source) {
  Parser parser(tokenize(text), source);
  return parser.parse();
}

BvhClip read_bvh(std::istream& in, const std::string& source) {
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) {
    throw BvhError(source + ": cannot read the text");
  }
  return parse_bvh(buffer.str(), source);
}

BvhClip read_bvh_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw BvhError(path + ": cannot open the file");
  }
  return read_bvh(in, path);
}

std::vector<std::string> list_bvh_files(const std::string& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (entry.path().extension() == ".bvh") {
      out.push_back(entry.path().string());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

void forward_kinematics(const BvhClip& clip, std::size_t frame, Pose& out) {
  const std::size_t n = clip.joints.size();
  out.position.resize(n);
  out.rotation.resize(n);
  const double* values = clip.frame(frame);
  for (std::size_t j = 0; j < n; ++j) {
    const BvhJoint& joint = clip.joints[j];
    glm::dvec3 translation = joint.offset;
    glm::dmat3 rotation(1.0);
    for (std::size_t c = 0; c < joint.channels.size(); ++c) {
      const double v = values[joint.first_channel + c];
      switch (joint.channels[c]) {
        case Channel::kXposition:
          translation.x += v;
          break;
        case Channel::kYposition:
          translation.y += v;
          break;
        case Channel::kZposition:
          translation.z += v;
          break;
        default:
          rotation = rotation * axis_rotation(joint.channels[c], v);
          break;
      }
    }
    if (joint.parent < 0) {
      out.position[j] = translation;
      out.rotation[j] = rotation;
    } else {
      const auto p = static_cast<std::size_t>(joint.parent);
      out.position[j] = out.position[p] + out.rotation[p] * translation;
      out.rotation[j] = out.rotation[p] * rotation;
    }
  }
}

}  // namespace embody::mocap
