// The Safety-Gym Point robot (point.xml) as constants: MODEL.md §3.1. Units in the names: metres, kg,
// seconds, newtons. The same numbers drive the batch integrator, the plain twin and the Box2D
// reference.
#pragma once

namespace ir2l::sim {

struct RobotModel {
  // geometry (body frame: x forward, y left; origin = sphere centre, 0.1 above the floor)
  float sphere_radius_m = 0.1f;
  float nose_offset_m = 0.1f;      // nose box centre at body (0.1, 0)
  float nose_half_size_m = 0.05f;  // nose box half-extent
  // Inertia about the body origin, derived exactly from point.xml (density 1: sphere 4/3 pi 1e-3
  // kg, nose 1e-3 kg). Double precision: the unsaturated yaw servo amplifies round-off ~4x per
  // substep (MODEL.md §3.3), so the 6-digit values of MODEL.md's table would miss its test vectors.
  double mass_kg = 0.0051887902047863905;
  double com_offset_m = 0.019272315135762316;  // COM at body (c, 0)
  double yaw_inertia_origin_kgm2 = 2.842182748581223e-05;
  // joint damping (implicit in MuJoCo's Euler integrator)
  double slide_damping_ns_per_m = 0.01;
  double hinge_damping_nms_per_rad = 0.005;
  // actuators: thrust = gear * clamp(u0, ±force_limit); servo = gear * clamp(u1 - kv*w, ±limit)
  double thrust_gear = 0.3;
  double thrust_force_limit = 0.05;
  double turn_gear = 0.3;
  double turn_kv = 0.3;  // kv = 1 times gear 0.3 acting on the joint velocity
  double turn_force_limit = 0.05;
  // time
  double substep_s = 0.002;
  int substeps = 10;
  // sensors
  double gravity_m_s2 = 9.81;
  double magnetic_y = -0.5;
};

// The box of Task Push (present in every task): MODEL.md §1.2 and §3.4.
struct BoxModel {
  float half_size_m = 0.2f;         // central square [-0.2, 0.2]^2
  float column_half_size_m = 0.1f;  // four corner squares centred at (±0.2, ±0.2)
  float column_offset_m = 0.2f;
  float mass_kg = 1.28e-4f;
  float yaw_inertia_kgm2 = 7.2533e-6f;
  float floor_friction = 1.0f;   // Coulomb mu against the floor
  float centre_height_m = 0.2f;  // for the 3-D push distances
};

}  // namespace ir2l::sim
