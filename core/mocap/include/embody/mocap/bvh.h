// BVH motion files: parsing and forward kinematics, in the file's own units and axes.
//
// The reader accepts any hierarchy and any channel order (each joint lists its own CHANNELS; a
// rotation is the product of the listed axis rotations in the listed order, R = R1 * R2 * R3, as
// the BVH format defines). End Sites become channel-less leaf joints named "<parent>_End", so the
// top of the head and the tips of the toes have positions too.
//
// Parsing works on text (a string or a stream), so it is testable without files; the file and
// folder readers are thin wrappers over it.
//
// Errors (a missing file, a malformed hierarchy, a short motion line) throw BvhError with the file
// name and line number: this is start-up code (docs/conventions.md, "Errors").
#pragma once

#include <cstddef>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

namespace embody::mocap {

class BvhError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Channel { kXposition, kYposition, kZposition, kXrotation, kYrotation, kZrotation };

struct BvhJoint {
  std::string name;
  int parent = -1;                // index into BvhClip::joints, -1 for the root
  glm::dvec3 offset{0.0};         // from the parent, in file units, parent's frame
  std::vector<Channel> channels;  // in file order; empty for End Sites
  std::size_t first_channel = 0;  // column of channels[0] in a motion row
  bool end_site = false;
};

struct BvhClip {
  std::vector<BvhJoint> joints;  // parents come before children
  std::vector<double> motion;    // frame_count rows of channel_count values, degrees / units
  std::size_t channel_count = 0;
  std::size_t frame_count = 0;
  double frame_time_s = 0.0;

  // Index of the joint with this exact name, or -1.
  int find(std::string_view name) const;
  const double* frame(std::size_t f) const { return motion.data() + f * channel_count; }
  // Drops the first n frames (for example a converter's T-pose at frame 0).
  void drop_leading_frames(std::size_t n);
};

// Parses BVH text; `source` names it in error messages.
BvhClip parse_bvh(std::string_view text, const std::string& source);
// Reads the rest of `in` and parses it; `source` names it in error messages.
BvhClip read_bvh(std::istream& in, const std::string& source);
// Reads and parses a file.
BvhClip read_bvh_file(const std::string& path);
// The *.bvh files directly in `dir`, sorted by name; none when the folder cannot be read.
std::vector<std::string> list_bvh_files(const std::string& dir);

// World transforms of every joint at one frame, in file units.
struct Pose {
  std::vector<glm::dvec3> position;
  std::vector<glm::dmat3> rotation;  // joint frame -> world
};
void forward_kinematics(const BvhClip& clip, std::size_t frame, Pose& out);

}  // namespace embody::mocap
