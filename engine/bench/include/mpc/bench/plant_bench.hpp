#pragma once
// How fast a plant's dynamics integrate: two plants of the same size driven through the same
// RK4 steps with the same held inputs, timed interleaved (A, B, A, B, ...) so machine noise
// hits both alike. `bench plants` compares each shipped robot with its equation-written twin.
#include "mpc/model/robot_model.hpp"

namespace mpc {

struct PlantSpeedSettings {
  double dt = 0.01;   ///< [s] period the input is held
  int steps = 1000;   ///< periods per run
  int substeps = 10;  ///< RK4 steps per period
  int repeats = 7;    ///< timed runs of each plant (after one warm-up each)
};

struct PlantSpeed {
  double a_median_ms = 0.0, b_median_ms = 0.0;  ///< one run of `steps` periods
  double final_difference = 0.0;                ///< max |x_a − x_b| at the end (the same dynamics: ~0)
  double ratio() const { return a_median_ms > 0.0 ? b_median_ms / a_median_ms : 0.0; }
};

/// Integrates a and b from x0 with the input u(t) = amplitude · sin(t) in every entry (the
/// same for both), each `repeats` times, interleaved. Throws InputError if the sizes differ.
PlantSpeed compare_plant_speed(const Plant& a, const Plant& b, const Eigen::VectorXd& x0, double amplitude,
                               const PlantSpeedSettings& settings = {});

}  // namespace mpc
