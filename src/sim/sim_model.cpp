#include "needle/sim/sim_model.hpp"

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "needle/core/constants.hpp"
#include "needle/scenario/voxel_boxes.hpp"

namespace needle {
namespace {

constexpr char kXmlFileName[] = "needle_quadrotor.xml";
constexpr int kErrorBufferSize = 1024;
// Contact buffer sizes (MuJoCo 2.2 preallocates them): a box-box pair gives up to 8 contacts,
// so this allows a dozen simultaneous touches. (The sizes set MuJoCo's preallocated stack:
// njmax 4096 would cost ~700 MB and seconds per model.)
constexpr int kMaxContacts = 100;
constexpr int kMaxConstraintRows = 600;
// Infinite for collisions; the size only matters for rendering.
constexpr double kGroundPlaneHalfSizeM = 1000.0;
constexpr double kStepRatioTolerance = 1e-9;
constexpr std::size_t kMaxRecordedContactsLimit = 1000000;

std::ostream& Vec(std::ostream& out, const Eigen::Vector3d& v) {
  return out << v.x() << ' ' << v.y() << ' ' << v.z();
}

std::int64_t CellKey(const Eigen::Vector3d& p, double cell) {
  // 21 bits per axis: enough for +-1e6 cells.
  constexpr std::int64_t kMask = (std::int64_t{1} << 21) - 1;
  const auto ix = static_cast<std::int64_t>(std::floor(p.x() / cell)) & kMask;
  const auto iy = static_cast<std::int64_t>(std::floor(p.y() / cell)) & kMask;
  const auto iz = static_cast<std::int64_t>(std::floor(p.z() / cell)) & kMask;
  return (ix << 42) | (iy << 21) | iz;
}

// MuJoCo reports through process-wide callbacks; without them a warning ("Pre-allocated
// contact buffer is full") is printed on stdout, which carries the CLI's JSON, and appended to
// MUJOCO_LOG.TXT in the working directory, and an error waits for Enter on stdin before it
// exits. Warnings go to stderr; an error (an engine invariant broken, e.g. its stack
// exhausted) is reported there too, then aborts: MuJoCo cannot continue after one.
void MujocoWarning(const char* message) { std::fprintf(stderr, "[warning] MuJoCo: %s\n", message); }
[[noreturn]] void MujocoError(const char* message) {
  std::fprintf(stderr, "[error] MuJoCo: %s\n", message);
  std::abort();
}
void InstallMujocoCallbacks() {
  static std::once_flag installed;  // MuJoCo's callbacks are process-wide by its API
  std::call_once(installed, [] {
    mju_user_warning = MujocoWarning;
    mju_user_error = MujocoError;
  });
}

}  // namespace

void SimModel::MjModelDeleter::operator()(mjModel_* model) const { mj_deleteModel(model); }

std::optional<SimObstacleRef> SimModel::obstacle_of_geom(int geom_id) const {
  if (geom_id < 0 || static_cast<std::size_t>(geom_id) >= obstacles_.size()) return std::nullopt;
  return obstacles_[static_cast<std::size_t>(geom_id)];
}

std::string SimOptions::Validate() const {
  if (!std::isfinite(physics_step_s) || physics_step_s <= 0.0) {
    return "physics_step_s must be finite and > 0";
  }
  if (ground_z_m && !std::isfinite(*ground_z_m)) return "ground_z_m must be finite";
  if (max_recorded_contacts > kMaxRecordedContactsLimit) {
    return "max_recorded_contacts must be <= " + std::to_string(kMaxRecordedContactsLimit) +
           " (the buffer is reserved up front)";
  }
  return {};
}

SimObstacles ObstaclesFromScenario(const Scenario& scenario,
                                   const std::vector<Eigen::Vector3d>& keep_near,
                                   double keep_within_m) {
  SimObstacles out;
  out.voxel_size_m = scenario.resolution_m;
  if (!scenario.ground_truth.empty()) {
    out.ground_truth = scenario.ground_truth;
    return out;
  }
  if (keep_near.empty()) {
    out.voxel_centers = scenario.cloud;
    return out;
  }
  if (!std::isfinite(keep_within_m) || keep_within_m <= 0.0) {
    throw std::invalid_argument("ObstaclesFromScenario: keep_within_m must be finite and > 0");
  }
  // Hash the reference points into cells of the keep distance: a voxel within reach of a
  // point lies in one of the 27 cells around its own.
  std::unordered_map<std::int64_t, std::vector<std::size_t>> cells;
  for (std::size_t i = 0; i < keep_near.size(); ++i) {
    cells[CellKey(keep_near[i], keep_within_m)].push_back(i);
  }
  const double reach2 = keep_within_m * keep_within_m;
  for (const Eigen::Vector3d& voxel : scenario.cloud) {
    bool keep = false;
    for (int dx = -1; dx <= 1 && !keep; ++dx)
      for (int dy = -1; dy <= 1 && !keep; ++dy)
        for (int dz = -1; dz <= 1 && !keep; ++dz) {
          const Eigen::Vector3d probe = voxel + keep_within_m * Eigen::Vector3d(dx, dy, dz);
          const auto it = cells.find(CellKey(probe, keep_within_m));
          if (it == cells.end()) continue;
          for (std::size_t i : it->second) {
            if ((keep_near[i] - voxel).squaredNorm() <= reach2) {
              keep = true;
              break;
            }
          }
        }
    if (keep) {
      out.voxel_centers.push_back(voxel);
    } else {
      ++out.voxels_culled;
    }
  }
  return out;
}

SimObstacles ObstaclesFromScenario(const Scenario& scenario, const Trajectory& reference,
                                   double keep_within_m, double sample_step_s) {
  if (!std::isfinite(sample_step_s) || sample_step_s <= 0.0) {
    throw std::invalid_argument("ObstaclesFromScenario: sample_step_s must be finite and > 0");
  }
  std::vector<Eigen::Vector3d> samples;
  if (!reference.empty()) {
    const double duration = reference.duration();
    const auto count = static_cast<std::size_t>(std::ceil(duration / sample_step_s));
    for (std::size_t k = 0; k <= count; ++k) {
      samples.push_back(reference.Evaluate(std::min(duration, k * sample_step_s)));
    }
  }
  return ObstaclesFromScenario(scenario, samples, keep_within_m);
}

std::string SimModelXml(const VehicleParams& vehicle, const SimObstacles& obstacles,
                        const SimOptions& options) {
  std::ostringstream xml;
  xml.precision(std::numeric_limits<double>::max_digits10);
  xml << "<mujoco model=\"needle_quadrotor\">\n"
      << "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n"
      << "  <option timestep=\"" << options.physics_step_s << "\" integrator=\""
      << (options.integrator == SimIntegrator::kRungeKutta4 ? "RK4" : "Euler")
      << "\" gravity=\"0 0 " << -kGravity << "\" density=\"0\" viscosity=\"0\"/>\n"
      << "  <size nconmax=\"" << kMaxContacts << "\" njmax=\"" << kMaxConstraintRows << "\"/>\n"
      << "  <worldbody>\n";
  // Obstacles first, so that their geom ids are 0..n-1 in this order.
  for (const GroundTruthBox& box : obstacles.ground_truth.boxes) {
    const Eigen::Quaterniond q(box.rotation);
    xml << "    <geom type=\"box\" pos=\"";
    Vec(xml, box.center) << "\" quat=\"" << q.w() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z()
                         << "\" size=\"";
    Vec(xml, box.half_extents) << "\"/>\n";
  }
  for (const GroundTruthCylinder& cyl : obstacles.ground_truth.cylinders) {
    // MuJoCo cylinders are centred, size = (radius, half height), axis along z.
    xml << "    <geom type=\"cylinder\" pos=\"" << cyl.center_xy.x() << ' ' << cyl.center_xy.y()
        << ' ' << cyl.base_z + 0.5 * cyl.height << "\" size=\"" << cyl.radius << ' '
        << 0.5 * cyl.height << "\"/>\n";
  }
  // The voxels merged into boxes of the same union: a room's 18 501 voxels are a few hundred
  // geoms, which keeps MuJoCo's collision pass (and the contact buffer) small.
  for (const GroundTruthBox& box : MergeVoxels(obstacles.voxel_centers, obstacles.voxel_size_m).boxes) {
    xml << "    <geom type=\"box\" pos=\"";
    Vec(xml, box.center) << "\" size=\"";
    Vec(xml, box.half_extents) << "\"/>\n";
  }
  if (options.ground_z_m) {
    xml << "    <geom type=\"plane\" pos=\"0 0 " << *options.ground_z_m << "\" size=\""
        << kGroundPlaneHalfSizeM << ' ' << kGroundPlaneHalfSizeM << " 1\"/>\n";
  }
  xml << "    <body name=\"vehicle\">\n"
      << "      <freejoint name=\"root\"/>\n"
      << "      <inertial pos=\"0 0 0\" mass=\"" << vehicle.mass_kg << "\" diaginertia=\"";
  Vec(xml, vehicle.inertia_kgm2) << "\"/>\n"
                                 << "      <geom name=\"vehicle_hull\" type=\"box\" size=\"";
  Vec(xml, vehicle.body_half_extents_m) << "\"/>\n"
                                        << "      <site name=\"imu\" pos=\"0 0 0\"/>\n";
  const RotorMixer mixer(vehicle);
  for (int i = 0; i < 4; ++i) {
    xml << "      <site name=\"rotor" << i << "\" pos=\"";
    Vec(xml, mixer.rotor_position(i)) << "\"/>\n";
  }
  xml << "    </body>\n  </worldbody>\n  <actuator>\n";
  // Actuator i: ctrl = rotor thrust [N] along the rotor axis at the rotor, plus its drag
  // reaction torque -s_i kappa f about the same axis (gear in the site frame).
  for (int i = 0; i < 4; ++i) {
    xml << "    <motor site=\"rotor" << i << "\" gear=\"0 0 1 0 0 "
        << -mixer.spin(i) * vehicle.rotor.drag_torque_ratio_m << "\"/>\n";
  }
  xml << "  </actuator>\n  <sensor>\n    <accelerometer name=\"imu_acc\" site=\"imu\"/>\n"
      << "  </sensor>\n</mujoco>\n";
  return xml.str();
}

// Friend of SimModel: fills its private handles.
struct SimModelBuilder {
  static SimModelResult Build(const VehicleParams& vehicle, const SimObstacles& obstacles,
                              const SimOptions& options) {
    const auto start = std::chrono::steady_clock::now();
    InstallMujocoCallbacks();
    SimModelResult result;
    if (std::string error = vehicle.Validate(); !error.empty()) {
      result.message = "vehicle: " + error;
      return result;
    }
    if (std::string error = options.Validate(); !error.empty()) {
      result.message = "options: " + error;
      return result;
    }
    const double tick_s = 1.0 / vehicle.rate_controller.rate_hz;
    const double ratio = tick_s / options.physics_step_s;
    const long steps = std::lround(ratio);
    if (steps < 1 || std::abs(ratio - steps) > kStepRatioTolerance * ratio) {
      result.message = "options: physics_step_s must divide the rate-loop period " +
                       std::to_string(tick_s) + " s";
      return result;
    }
    if (!std::isfinite(obstacles.voxel_size_m) || obstacles.voxel_size_m <= 0.0) {
      result.message = "obstacles: voxel_size_m must be finite and > 0";
      return result;
    }

    std::string xml;
    try {
      xml = SimModelXml(vehicle, obstacles, options);
    } catch (const std::invalid_argument& e) {
      result.message = std::string("obstacles: ") + e.what();
      return result;
    }
    // mjVFS holds 2000 file slots (about 2 MB): on the heap.
    auto vfs = std::make_unique<mjVFS>();
    mj_defaultVFS(vfs.get());
    if (mj_makeEmptyFileVFS(vfs.get(), kXmlFileName, static_cast<int>(xml.size())) != 0) {
      result.message = "MuJoCo: cannot create the in-memory model file";
      return result;
    }
    const int file = mj_findFileVFS(vfs.get(), kXmlFileName);
    std::memcpy(vfs->filedata[file], xml.data(), xml.size());
    char error[kErrorBufferSize] = {};
    mjModel* raw = mj_loadXML(kXmlFileName, vfs.get(), error, kErrorBufferSize);
    mj_deleteVFS(vfs.get());
    if (raw == nullptr) {
      result.message = std::string("MuJoCo: model compile failed: ") + error;
      return result;
    }

    std::shared_ptr<SimModel> model(new SimModel(vehicle, options));
    model->model_.reset(raw);
    model->steps_per_tick_ = static_cast<int>(steps);
    model->body_id_ = mj_name2id(raw, mjOBJ_BODY, "vehicle");
    model->hull_geom_id_ = mj_name2id(raw, mjOBJ_GEOM, "vehicle_hull");
    model->accelerometer_adr_ = raw->sensor_adr[mj_name2id(raw, mjOBJ_SENSOR, "imu_acc")];
    for (std::size_t i = 0; i < obstacles.ground_truth.boxes.size(); ++i) {
      model->obstacles_.push_back({ObstacleKind::kBox, i});
    }
    for (std::size_t i = 0; i < obstacles.ground_truth.cylinders.size(); ++i) {
      model->obstacles_.push_back({ObstacleKind::kCylinder, i});
    }
    const std::size_t voxel_boxes = MergeVoxels(obstacles.voxel_centers, obstacles.voxel_size_m).boxes.size();
    for (std::size_t i = 0; i < voxel_boxes; ++i) model->obstacles_.push_back({ObstacleKind::kVoxel, i});
    if (options.ground_z_m) model->obstacles_.push_back({ObstacleKind::kGround, 0});
    // Invariant of the generated XML: obstacle geoms come first, all on the world body.
    const auto n = static_cast<int>(model->obstacles_.size());
    if (model->hull_geom_id_ != n || raw->ngeom != n + 1 || raw->nu != 4 || raw->nv != 6) {
      throw std::logic_error("BuildSimModel: generated MuJoCo model has an unexpected layout");
    }
    for (int g = 0; g < n; ++g) {
      if (raw->geom_bodyid[g] != 0) {
        throw std::logic_error("BuildSimModel: obstacle geom not on the world body");
      }
    }
    result.status = Status::kSuccess;
    result.obstacle_geoms = static_cast<std::size_t>(n);
    result.model = std::move(model);
    result.build_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
  }
};

SimModelResult BuildSimModel(const VehicleParams& vehicle, const SimObstacles& obstacles,
                             const SimOptions& options) {
  return SimModelBuilder::Build(vehicle, obstacles, options);
}

}  // namespace needle
