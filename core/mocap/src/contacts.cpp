// Foot contact from captured joints (contacts.h).
#include "embody/mocap/contacts.h"

#include <algorithm>
#include <cmath>

namespace embody::mocap {
namespace {

constexpr std::size_t kAnkle[2] = {kLeftAnkle, kRightAnkle};
constexpr std::size_t kToe[2] = {kLeftToe, kRightToe};

// The local ground level of a joint pair (left and right ankles, or toes) at each tick: the lower
// of the two within +-window ticks. Captured floors drift by a few centimetres over a clip.
std::vector<double> local_low(const std::vector<JointPositions>& body, std::size_t left,
                              std::size_t right, std::size_t window) {
  const std::size_t n = body.size();
  std::vector<double> both(n);
  for (std::size_t t = 0; t < n; ++t) {
    both[t] = std::min(body[t][left].y, body[t][right].y);
  }
  std::vector<double> low(n);
  for (std::size_t t = 0; t < n; ++t) {
    const std::size_t a = t > window ? t - window : 0;
    const std::size_t b = std::min(n, t + window + 1);
    low[t] = *std::min_element(both.begin() + static_cast<std::ptrdiff_t>(a),
                               both.begin() + static_cast<std::ptrdiff_t>(b));
  }
  return low;
}

}  // namespace

double horizontal_speed(const std::vector<JointPositions>& body, std::size_t t, std::size_t joint,
                        double tick_hz) {
  if (body.size() < 2) {
    return 0.0;
  }
  const std::size_t a = t == 0 ? 0 : t - 1;
  const std::size_t b = std::min(t + 1, body.size() - 1);
  const glm::dvec3 d = body[b][joint] - body[a][joint];
  return std::sqrt(d.x * d.x + d.z * d.z) * tick_hz / static_cast<double>(b - a);
}

void remove_short_runs(std::vector<bool>& v, std::size_t min_run, bool value) {
  std::size_t i = 0;
  while (i < v.size()) {
    if (v[i] != value) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < v.size() && v[j] == value) {
      ++j;
    }
    const bool bounded = i > 0 && j < v.size();
    if (bounded && j - i < min_run) {
      std::fill(v.begin() + static_cast<std::ptrdiff_t>(i),
                v.begin() + static_cast<std::ptrdiff_t>(j), !value);
    }
    i = j;
  }
}

FootContacts detect_contacts(const std::vector<JointPositions>& body, double tick_hz,
                             const ContactOptions& options) {
  FootContacts contacts;
  if (body.empty()) {
    return contacts;
  }
  const auto min_run =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(options.min_run_s * tick_hz)));
  const auto window = static_cast<std::size_t>(std::lround(options.ground_window_s * tick_hz));
  const std::vector<double> ankle_low = local_low(body, kLeftAnkle, kRightAnkle, window);
  const std::vector<double> toe_low = local_low(body, kLeftToe, kRightToe, window);
  for (int foot = 0; foot < 2; ++foot) {
    std::vector<bool>& c = contacts[static_cast<std::size_t>(foot)];
    c.resize(body.size());
    for (std::size_t t = 0; t < body.size(); ++t) {
      const bool toe_down = body[t][kToe[foot]].y - toe_low[t] < options.height_m &&
                            horizontal_speed(body, t, kToe[foot], tick_hz) < options.speed_mps;
      const bool ankle_down = body[t][kAnkle[foot]].y - ankle_low[t] < options.height_m &&
                              horizontal_speed(body, t, kAnkle[foot], tick_hz) < options.speed_mps;
      c[t] = toe_down || ankle_down;
    }
    remove_short_runs(c, min_run, false);
    remove_short_runs(c, min_run, true);
  }
  return contacts;
}

}  // namespace embody::mocap
