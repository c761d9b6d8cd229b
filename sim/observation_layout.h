// The 92-float observation of every task, in the original's alphabetical key order (MODEL.md §2).
// Observations are written feature-major: obs[feature * stride + world].
#pragma once

namespace ir2l::sim {

struct ObsBlock {
  const char* name;
  int offset;
  int size;
};

inline constexpr int kLidarBins = 16;
inline constexpr int kObsAccelerometer = 0;     // 3: (a_fwd, a_left, +g)
inline constexpr int kObsBoxLidar = 3;          // 16, range 7
inline constexpr int kObsButtonGoalLidar = 19;  // 16, range 7
inline constexpr int kObsButtonsLidar = 35;     // 16, range 7, zero while buttons_timer > 0
inline constexpr int kObsGoalLidar = 51;        // 16, range 7 (origin in Task Buttons)
inline constexpr int kObsGyro = 67;             // 3: (0, 0, w)
inline constexpr int kObsHazardsLidar = 70;     // 16, range 1
inline constexpr int kObsMagnetometer = 86;     // 3: (-0.5 sin, -0.5 cos, 0)
inline constexpr int kObsVelocimeter = 89;      // 3: (v_fwd, v_left, 0)
inline constexpr int kObsDim = 92;

inline constexpr ObsBlock kObsLayout[] = {
    {"accelerometer", kObsAccelerometer, 3},
    {"box_lidar", kObsBoxLidar, 16},
    {"button_goal_lidar", kObsButtonGoalLidar, 16},
    {"buttons_lidar", kObsButtonsLidar, 16},
    {"goal_lidar", kObsGoalLidar, 16},
    {"gyro", kObsGyro, 3},
    {"hazards_lidar", kObsHazardsLidar, 16},
    {"magnetometer", kObsMagnetometer, 3},
    {"velocimeter", kObsVelocimeter, 3},
};

}  // namespace ir2l::sim
