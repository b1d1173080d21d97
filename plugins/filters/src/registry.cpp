// The plugin library `kinfuse_filters`: the five Filter plugins.
#include "kinfuse/plugin.hpp"
#include "kinfuse_filters/complementary.hpp"
#include "kinfuse_filters/gyro_integration.hpp"
#include "kinfuse_filters/mekf.hpp"
#include "kinfuse_filters/quat_rate_ekf.hpp"
#include "kinfuse_filters/vqf.hpp"

using kinfuse::filters::Complementary;
using kinfuse::filters::GravityEkf;
using kinfuse::filters::GyroIntegration;
using kinfuse::filters::Mekf;
using kinfuse::filters::ModelEkf;

KINFUSE_PLUGIN_LIBRARY(
    KINFUSE_PLUGIN_CLASS(ModelEkf, "model_ekf", kFilter, "1.0.0",
                         "The paper's model-based EKF (eqs 16-26): 18 states, accelerometer by "
                         "eq 2 with a1 and r1, magnetometer by eq 14"),
    KINFUSE_PLUGIN_CLASS(GravityEkf, "gravity_ekf", kFilter, "1.0.0",
                         "The same EKF with the accelerometer modelled as gravity alone"),
    KINFUSE_PLUGIN_CLASS(Mekf, "mekf", kFilter, "1.0.0",
                         "Multiplicative EKF on the unit quaternion with gyro bias, kinematic "
                         "accelerometer (eq 2) and heading-only magnetometer"),
    KINFUSE_PLUGIN_CLASS(GyroIntegration, "gyro_integration", kFilter, "1.0.0",
                         "Strapdown gyroscope integration from the start-up orientation"),
    KINFUSE_PLUGIN_CLASS(Complementary, "complementary", kFilter, "1.0.0",
                         "Mahony's complementary filter (kp, ki), optional eq-2 dynamic "
                         "compensation and heading-only magnetometer"),
    KINFUSE_PLUGIN_CLASS(kinfuse::filters::Vqf, "vqf", kFilter, "1.0.0",
                         "VQF-class filter (Laidig & Seel 2023): accelerometer low-passed in an "
                         "almost inertial frame, heading-only magnetometer with disturbance "
                         "rejection, gyro-bias Kalman filter in motion and at rest"));
