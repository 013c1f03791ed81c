// embody-example: feed the body solver a scripted walk and print every foot event.
//
//   embody-example [seed|embody]
//
// The user stands for 1 s, walks 3 m forward (-Z) at 1 m/s, stops, side-steps 0.6 m to the right
// and turns 90° left in place. The HMD bobs a little, the controllers swing at the sides.
#include <cmath>
#include <cstdio>
#include <cstring>

#include <embody/core/body_solver.h>

namespace core = embody::core;

namespace {

// The scripted input at time t: HMD and controllers in world space (+Y up, -Z forward).
core::TrackingInput scripted_input(double t) {
  core::TrackingInput in;
  in.time_s = t;
  float z = 0.f, x = 0.f, yaw = 0.f;
  if (t > 1.0 && t <= 4.0) {
    z = -float(t - 1.0);  // 1 m/s forward
  } else if (t > 4.0) {
    z = -3.f;
  }
  if (t > 5.0 && t <= 6.0) {
    x = 0.6f * float(t - 5.0);  // side-step right
  } else if (t > 6.0) {
    x = 0.6f;
  }
  if (t > 7.0 && t <= 8.0) {
    yaw = 1.5707963f * float(t - 7.0);  // turn left (CCW from above)
  } else if (t > 8.0) {
    yaw = 1.5707963f;
  }
  const bool walking = t > 1.0 && t <= 4.0;
  const float bob = walking ? 0.02f * std::sin(float(t) * 2.f * 3.14159265f * 1.8f) : 0.f;
  const glm::quat heading = glm::angleAxis(yaw, glm::vec3(0.f, 1.f, 0.f));
  in.hmd.position_ws = {x, 1.63f + bob, z};
  in.hmd.orientation_ws = heading;
  const float swing = walking ? 0.15f * std::sin(float(t) * 3.14159265f * 1.8f) : 0.f;
  in.left_controller.position_ws = in.hmd.position_ws + heading * glm::vec3(-0.25f, -0.75f, swing);
  in.right_controller.position_ws = in.hmd.position_ws + heading * glm::vec3(0.25f, -0.75f, -swing);
  in.left_controller.orientation_ws = heading;
  in.right_controller.orientation_ws = heading;
  return in;
}

}  // namespace

int main(int argc, char** argv) {
  const bool seed = argc > 1 && std::strcmp(argv[1], "seed") == 0;
  const core::SolverParams params =
      seed ? core::SolverParams::seed() : core::SolverParams::embody();
  core::BodySolver solver;
  const core::CalibrationError calibration =
      solver.calibrate(core::BodyProfile::average_male(), params, scripted_input(0.0));
  if (calibration != core::CalibrationError::ok) {
    std::printf("calibration failed: %.*s\n", int(core::to_string(calibration).size()),
                core::to_string(calibration).data());
    return 1;
  }
  std::printf("preset %s, stature %.3f m (from eye height 1.63 m)\n", seed ? "seed" : "embody",
              double(solver.stature_m()));
  constexpr float kDt = 1.f / 60.f;
  core::SolveOutput out;
  int steps = 0;
  for (int tick = 1; tick <= 10 * 60; ++tick) {
    const double t = tick * double(kDt);
    const core::InputError error = solver.step(kDt, scripted_input(t), out);
    if (error != core::InputError::ok) {
      std::printf("tick %d rejected: %.*s\n", tick, int(core::to_string(error).size()),
                  core::to_string(error).data());
      return 1;
    }
    for (int e = 0; e < out.event_count; ++e) {
      const core::StepEvent& ev = out.events[e];
      const auto kind = core::to_string(ev.kind);
      steps += ev.kind == core::StepEventKind::step_landed;
      std::printf(
          "t=%6.3f s  %-5s %-13.*s at (%+.2f, %+.2f)  target (%+.2f, %+.2f)  theta %5.1f deg"
          "  phi %+6.1f deg\n",
          t, ev.foot == core::Foot::left ? "left" : "right", int(kind.size()), kind.data(),
          double(ev.position_ws.x), double(ev.position_ws.z), double(ev.target_ws.x),
          double(ev.target_ws.z), double(out.theta_rad) * 57.2957795,
          double(out.phi_rad) * 57.2957795);
    }
  }
  const auto& hips = out.world[core::index_of(core::Joint::hips)].position;
  std::printf("%d steps landed; hips end at (%+.2f, %.2f, %+.2f)\n", steps, double(hips.x),
              double(hips.y), double(hips.z));
  return 0;
}
