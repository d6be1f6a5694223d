// Mixer: exact inverse inside the rotor range; outside it, the priorities roll/pitch >
// collective > yaw, and rotor thrusts always inside [min, max].
#include "needle/sim/rotor_mixer.hpp"

#include <gtest/gtest.h>

#include <random>

namespace needle {
namespace {

TEST(RotorMixer, HoverSplitsTheWeightEvenly) {
  const VehicleParams p;
  const RotorMixer mixer(p);
  const MixerOutput out = mixer.Mix(p.mass_kg * 9.81, Eigen::Vector3d::Zero());
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(out.rotor_thrust_n(i), p.mass_kg * 9.81 / 4, 1e-12);
  EXPECT_FALSE(out.yaw_reduced || out.collective_shifted || out.roll_pitch_reduced);
}

TEST(RotorMixer, TorqueSignsFollowTheRotorLayout) {
  const RotorMixer mixer{VehicleParams{}};
  // More thrust on the left rotors (y > 0: 0 and 1) rolls right-side down: +tau_x.
  EXPECT_GT(mixer.Wrench(Eigen::Vector4d(1, 1, 0, 0))(1), 0.0);
  // More thrust at the front (x > 0: rotors 0 and 3) pitches nose up: -tau_y.
  EXPECT_LT(mixer.Wrench(Eigen::Vector4d(1, 0, 0, 1))(2), 0.0);
  // Rotors 0 and 2 spin clockwise (s = -1): their drag yaws the body counter-clockwise.
  EXPECT_GT(mixer.Wrench(Eigen::Vector4d(1, 0, 1, 0))(3), 0.0);
}

TEST(RotorMixer, InvertsTheAllocationInsideTheRange) {
  const VehicleParams p;
  const RotorMixer mixer(p);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> thrust(p.MinRotorThrustN() + 1e-3, p.MaxRotorThrustN() - 1e-3);
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::Vector4d f(thrust(rng), thrust(rng), thrust(rng), thrust(rng));
    const Eigen::Vector4d w = mixer.Wrench(f);
    const MixerOutput out = mixer.Mix(w(0), w.tail<3>());
    EXPECT_LT((out.rotor_thrust_n - f).norm(), 1e-9);
    EXPECT_FALSE(out.yaw_reduced || out.collective_shifted || out.roll_pitch_reduced);
  }
}

TEST(RotorMixer, SaturationKeepsRollPitchFirstThenCollectiveThenYaw) {
  const VehicleParams p;
  const RotorMixer mixer(p);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double fmax = p.MaxRotorThrustN();
  int yaw_cases = 0, shift_cases = 0, rp_cases = 0;
  for (int trial = 0; trial < 5000; ++trial) {
    const double collective = (0.5 + 0.5 * u(rng)) * 4.2 * fmax;  // up to beyond the maximum
    const Eigen::Vector3d torque(2.0 * u(rng), 2.0 * u(rng), 0.3 * u(rng));
    const MixerOutput out = mixer.Mix(collective, torque);
    const Eigen::Vector4d w = mixer.Wrench(out.rotor_thrust_n);
    EXPECT_GE(out.rotor_thrust_n.minCoeff(), p.MinRotorThrustN() - 1e-12);
    EXPECT_LE(out.rotor_thrust_n.maxCoeff(), fmax + 1e-12);
    if (!out.roll_pitch_reduced) {
      EXPECT_NEAR(w(1), torque.x(), 1e-9);
      EXPECT_NEAR(w(2), torque.y(), 1e-9);
    } else {
      ++rp_cases;
      // Direction of the roll/pitch torque kept.
      EXPECT_NEAR(w(1) * torque.y() - w(2) * torque.x(), 0.0, 1e-9);
    }
    if (!out.collective_shifted && !out.roll_pitch_reduced) {
      EXPECT_NEAR(w(0), collective, 1e-9);
    }
    shift_cases += out.collective_shifted ? 1 : 0;
    if (out.yaw_reduced) {
      ++yaw_cases;
      EXPECT_LT(std::abs(w(3)), std::abs(torque.z()) + 1e-12);
      EXPECT_GE(w(3) * torque.z(), -1e-15);  // never reversed
    } else if (!out.roll_pitch_reduced) {
      EXPECT_NEAR(w(3), torque.z(), 1e-9);
    }
  }
  // The sample exercises every branch.
  EXPECT_GT(yaw_cases, 100);
  EXPECT_GT(shift_cases, 100);
  EXPECT_GT(rp_cases, 10);
}

}  // namespace
}  // namespace needle
