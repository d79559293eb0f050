#include "datasets/depth_sensor.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>

#include "datasets/internal/embree.h"

#include "perception/geometry/errors.h"

namespace binpick::datasets {

using geometry::GeometryError;

void Camera::Validate() const {
  K.Validate();
  if (!(near_m > 0) || !(far_m > near_m) || !std::isfinite(far_m)) {
    throw GeometryError("camera " + name + ": need 0 < near_m < far_m, got near_m " +
                        std::to_string(near_m) + ", far_m " + std::to_string(far_m));
  }
  if (!X_WS.matrix().allFinite()) throw GeometryError("camera " + name + ": X_WS is not finite");
  if (!(depth_scale_mm > 0)) {
    throw GeometryError("camera " + name + ": depth_scale_mm must be positive");
  }
}

Camera CameraPreset(const std::string& name) {
  Camera c;
  c.name = name;
  if (name == "industrial_sxga") {
    c.K = {1280, 1024, 1500.0, 1500.0, 639.5, 511.5};
    c.near_m = 0.5;
    c.far_m = 1.5;
    c.p_SProjector = {0.15, 0.0, 0.0};
  } else if (name == "vga") {
    c.K = {640, 480, 525.0, 525.0, 319.5, 239.5};
    c.near_m = 0.3;
    c.far_m = 3.0;
    c.p_SProjector = {0.075, 0.0, 0.0};
  } else {
    std::string known;
    for (const auto& n : CameraPresetNames()) known += (known.empty() ? "" : ", ") + n;
    throw GeometryError("unknown camera preset \"" + name + "\" (known: " + known + ")");
  }
  return c;
}

std::vector<std::string> CameraPresetNames() { return {"industrial_sxga", "vga"}; }

SensorArtefacts SensorArtefacts::Typical(std::uint64_t seed) {
  SensorArtefacts a;
  a.noise_sigma_m = 0.00015;
  a.noise_sigma_per_m2 = 0.0003;
  a.max_incidence_deg = 75.0;
  a.projector_shadow = true;
  a.quantisation_m = 0.0001;
  a.seed = seed;
  return a;
}

void SensorArtefacts::Validate() const {
  if (!(noise_sigma_m >= 0) || !(noise_sigma_per_m2 >= 0)) {
    throw GeometryError("sensor artefacts: noise sigmas must be >= 0");
  }
  if (!(max_incidence_deg > 0 && max_incidence_deg <= 90)) {
    throw GeometryError("sensor artefacts: max_incidence_deg must be in (0, 90], got " +
                        std::to_string(max_incidence_deg));
  }
  if (!(quantisation_m >= 0)) throw GeometryError("sensor artefacts: quantisation_m must be >= 0");
}

namespace {

constexpr int kTile = 4;  // 4 x 4 pixels: one 16-ray packet.

// A counter-based standard normal: the same (seed, pixel) always gives the same number, so the
// frame does not depend on how rows are split between threads.
std::uint64_t SplitMix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

double Gaussian(std::uint64_t seed, std::uint64_t pixel) {
  const std::uint64_t a = SplitMix(seed * 0x632BE59BD9B4E019ull + pixel);
  const std::uint64_t b = SplitMix(a);
  const double u1 = (static_cast<double>(a >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  const double u2 = static_cast<double>(b >> 11) * (1.0 / 9007199254740992.0);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

// The pixel region to trace and how rows are shared between threads.
struct Region {
  int u0 = 0, v0 = 0, u1 = 0, v1 = 0;  // [u0, u1) x [v0, v1)
};

template <class TileFn>
void ForEachTile(const Region& region, TileFn&& tile) {
  const int tiles_v = (region.v1 - region.v0 + kTile - 1) / kTile;
  const int threads = std::max(1, std::min<int>(static_cast<int>(std::thread::hardware_concurrency()),
                                                tiles_v));
  const auto work = [&](int t) {
    for (int tv = t; tv < tiles_v; tv += threads) {
      const int v = region.v0 + tv * kTile;
      for (int u = region.u0; u < region.u1; u += kTile) tile(u, v);
    }
  };
  if (threads == 1) {
    work(0);
    return;
  }
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work, t);
  work(0);
  for (auto& th : pool) th.join();
}

// Fills a packet with the camera rays of the 4x4 tile at (u, v); returns how many are valid.
int FillPacket(const Camera& camera, const Region& region, int u, int v, RTCRayHit16& rh,
               int* valid) {
  const Eigen::Matrix3d R = camera.X_WS.linear();
  const Eigen::Vector3d o = camera.X_WS.translation();
  int count = 0;
  for (int k = 0; k < 16; ++k) {
    const int pu = u + (k % kTile);
    const int pv = v + (k / kTile);
    valid[k] = (pu < region.u1 && pv < region.v1) ? -1 : 0;
    count += valid[k] != 0;
    const Eigen::Vector3d d_S((pu - camera.K.cx) / camera.K.fx, (pv - camera.K.cy) / camera.K.fy, 1.0);
    const Eigen::Vector3d d = R * d_S;
    rh.ray.org_x[k] = static_cast<float>(o.x());
    rh.ray.org_y[k] = static_cast<float>(o.y());
    rh.ray.org_z[k] = static_cast<float>(o.z());
    rh.ray.dir_x[k] = static_cast<float>(d.x());
    rh.ray.dir_y[k] = static_cast<float>(d.y());
    rh.ray.dir_z[k] = static_cast<float>(d.z());
    rh.ray.tnear[k] = 0.0f;
    rh.ray.tfar[k] = std::numeric_limits<float>::infinity();
    rh.ray.time[k] = 0.0f;
    rh.ray.mask[k] = 0xFFFFFFFFu;
    rh.ray.id[k] = static_cast<unsigned>(k);
    rh.ray.flags[k] = 0;
    rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
  }
  return count;
}

}  // namespace

namespace internal {

RTCDevice SharedEmbreeDevice() {
  static RTCDevice device = rtcNewDevice(nullptr);
  return device;
}

RTCScene BuildEmbreeScene(const std::vector<SceneObject>& objects, const std::vector<std::size_t>& which) {
  RTCScene scene = rtcNewScene(SharedEmbreeDevice());
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_MEDIUM);
  for (std::size_t index : which) {
    const SceneObject& object = objects[index];
    const auto& mesh = *object.mesh;
    RTCGeometry geometry = rtcNewGeometry(SharedEmbreeDevice(), RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
        mesh.vertices.size()));
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
      const Eigen::Vector3d p = object.X_WO * mesh.vertices[v];
      vertices[3 * v] = static_cast<float>(p.x());
      vertices[3 * v + 1] = static_cast<float>(p.y());
      vertices[3 * v + 2] = static_cast<float>(p.z());
    }
    auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
        mesh.triangles.size()));
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
      for (int k = 0; k < 3; ++k) indices[3 * t + k] = static_cast<unsigned>(mesh.triangles[t][k]);
    }
    rtcCommitGeometry(geometry);
    rtcAttachGeometryByID(scene, geometry, static_cast<unsigned>(index));
    rtcReleaseGeometry(geometry);
  }
  rtcCommitScene(scene);
  return scene;
}

}  // namespace internal

using internal::BuildEmbreeScene;

struct DepthSensor::Impl {
  std::vector<SceneObject> objects;
  RTCScene scene = nullptr;

  ~Impl() {
    if (scene != nullptr) rtcReleaseScene(scene);
  }
};

DepthSensor::DepthSensor(const std::vector<SceneObject>& scene) : impl_(std::make_unique<Impl>()) {
  impl_->objects = scene;
  std::vector<std::size_t> all;
  for (std::size_t i = 0; i < scene.size(); ++i) {
    if (!scene[i].mesh) throw GeometryError("scene object " + std::to_string(i) + " has no mesh");
    if (!scene[i].X_WO.matrix().allFinite()) {
      throw GeometryError("scene object " + std::to_string(i) + " has a non-finite pose");
    }
    all.push_back(i);
  }
  impl_->scene = BuildEmbreeScene(impl_->objects, all);
}

DepthSensor::~DepthSensor() = default;

std::size_t DepthSensor::size() const { return impl_->objects.size(); }

SensorFrame DepthSensor::Render(const Camera& camera, const SensorArtefacts& artefacts) const {
  camera.Validate();
  artefacts.Validate();
  const int w = camera.K.width;
  const int h = camera.K.height;
  SensorFrame frame;
  frame.depth = geometry::DepthImage(w, h);
  frame.normals_S.assign(static_cast<std::size_t>(w) * h, Eigen::Vector3f::Zero());
  frame.labels.assign(static_cast<std::size_t>(w) * h, -1);
  const Eigen::Matrix3d R_SW = camera.X_WS.linear().transpose();
  const Eigen::Vector3d p_WProjector = camera.X_WS * camera.p_SProjector;
  const double cos_max = std::cos(artefacts.max_incidence_deg * M_PI / 180.0);
  const bool grazing = artefacts.max_incidence_deg < 90.0;
  const bool noise = artefacts.noise_sigma_m > 0 || artefacts.noise_sigma_per_m2 > 0;
  const Region region{0, 0, w, h};
  ForEachTile(region, [&](int u, int v) {
    alignas(64) RTCRayHit16 rh;
    alignas(64) int valid[16];
    FillPacket(camera, region, u, v, rh, valid);
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    rtcIntersect16(valid, impl_->scene, &context, &rh);
    alignas(64) RTCRay16 shadow;
    alignas(64) int shadow_valid[16];
    float z[16];
    for (int k = 0; k < 16; ++k) {
      shadow_valid[k] = 0;
      z[k] = 0.0f;
      if (valid[k] == 0 || rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
      const std::size_t pixel = static_cast<std::size_t>(v + k / kTile) * w + (u + k % kTile);
      const Eigen::Vector3d d_W(rh.ray.dir_x[k], rh.ray.dir_y[k], rh.ray.dir_z[k]);
      Eigen::Vector3d n_W(rh.hit.Ng_x[k], rh.hit.Ng_y[k], rh.hit.Ng_z[k]);
      n_W.normalize();
      if (n_W.dot(d_W) > 0) n_W = -n_W;  // Face the camera.
      frame.labels[pixel] = impl_->objects[rh.hit.geomID[k]].label;
      frame.normals_S[pixel] = (R_SW * n_W).cast<float>();
      const double t = rh.ray.tfar[k];
      if (t < camera.near_m || t > camera.far_m) continue;
      if (grazing && -n_W.dot(d_W) / d_W.norm() < cos_max) continue;
      z[k] = static_cast<float>(t);
      if (artefacts.projector_shadow) {
        const Eigen::Vector3d p_W = camera.X_WS.translation() + t * d_W;
        const Eigen::Vector3d to_projector = p_WProjector - p_W;
        if (n_W.dot(to_projector) <= 0) {
          z[k] = 0.0f;  // The projector sees the back of this surface.
          continue;
        }
        shadow_valid[k] = -1;
        shadow.org_x[k] = static_cast<float>(p_W.x());
        shadow.org_y[k] = static_cast<float>(p_W.y());
        shadow.org_z[k] = static_cast<float>(p_W.z());
        shadow.dir_x[k] = static_cast<float>(to_projector.x());
        shadow.dir_y[k] = static_cast<float>(to_projector.y());
        shadow.dir_z[k] = static_cast<float>(to_projector.z());
        // Start 0.1 mm off the surface (in units of the ~1 m ray) so the surface does not
        // shadow itself.
        shadow.tnear[k] = static_cast<float>(1e-4 / to_projector.norm());
        shadow.tfar[k] = 1.0f;
        shadow.time[k] = 0.0f;
        shadow.mask[k] = 0xFFFFFFFFu;
        shadow.id[k] = static_cast<unsigned>(k);
        shadow.flags[k] = 0;
      }
    }
    if (artefacts.projector_shadow) {
      bool any = false;
      for (int k = 0; k < 16; ++k) any = any || shadow_valid[k] != 0;
      if (any) {
        RTCIntersectContext shadow_context;
        rtcInitIntersectContext(&shadow_context);
        rtcOccluded16(shadow_valid, impl_->scene, &shadow_context, &shadow);
        for (int k = 0; k < 16; ++k) {
          if (shadow_valid[k] != 0 && shadow.tfar[k] < 0.0f) z[k] = 0.0f;  // Occluded.
        }
      }
    }
    for (int k = 0; k < 16; ++k) {
      if (z[k] <= 0.0f) continue;
      const std::size_t pixel = static_cast<std::size_t>(v + k / kTile) * w + (u + k % kTile);
      double depth = z[k];
      if (noise) {
        const double sigma = artefacts.noise_sigma_m + artefacts.noise_sigma_per_m2 * depth * depth;
        depth += sigma * Gaussian(artefacts.seed, pixel);
      }
      if (artefacts.quantisation_m > 0) {
        depth = std::round(depth / artefacts.quantisation_m) * artefacts.quantisation_m;
      }
      if (depth < camera.near_m || depth > camera.far_m) continue;
      frame.depth.depth[pixel] = static_cast<float>(depth);
    }
  });
  return frame;
}

void DepthSensor::TraceBare(const Camera& camera, std::vector<float>& depth) const {
  const int w = camera.K.width;
  const int h = camera.K.height;
  depth.assign(static_cast<std::size_t>(w) * h, 0.0f);
  const Region region{0, 0, w, h};
  ForEachTile(region, [&](int u, int v) {
    alignas(64) RTCRayHit16 rh;
    alignas(64) int valid[16];
    FillPacket(camera, region, u, v, rh, valid);
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    rtcIntersect16(valid, impl_->scene, &context, &rh);
    for (int k = 0; k < 16; ++k) {
      if (valid[k] == 0 || rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
      depth[static_cast<std::size_t>(v + k / kTile) * w + (u + k % kTile)] = rh.ray.tfar[k];
    }
  });
}

std::vector<std::uint8_t> DepthSensor::RenderAlone(std::size_t index, const Camera& camera) const {
  camera.Validate();
  if (index >= impl_->objects.size()) {
    throw GeometryError("RenderAlone: no object " + std::to_string(index) + " (scene has " +
                        std::to_string(impl_->objects.size()) + ")");
  }
  const int w = camera.K.width;
  const int h = camera.K.height;
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(w) * h, 0);
  // The projected bounding box of the object; the whole image if any corner is behind.
  const SceneObject& object = impl_->objects[index];
  const Eigen::AlignedBox3d box = object.mesh->BoundingBox();
  const Eigen::Isometry3d X_SO = camera.X_WS.inverse() * object.X_WO;
  Region region{w, h, 0, 0};
  bool behind = false;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d p_S = X_SO * box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c));
    if (p_S.z() <= 1e-6) {
      behind = true;
      break;
    }
    const Eigen::Vector2d uv = camera.K.Project(p_S);
    region.u0 = std::min(region.u0, static_cast<int>(std::floor(uv.x())));
    region.v0 = std::min(region.v0, static_cast<int>(std::floor(uv.y())));
    region.u1 = std::max(region.u1, static_cast<int>(std::ceil(uv.x())) + 1);
    region.v1 = std::max(region.v1, static_cast<int>(std::ceil(uv.y())) + 1);
  }
  if (behind) region = {0, 0, w, h};
  region.u0 = std::clamp(region.u0, 0, w);
  region.v0 = std::clamp(region.v0, 0, h);
  region.u1 = std::clamp(region.u1, 0, w);
  region.v1 = std::clamp(region.v1, 0, h);
  if (region.u0 >= region.u1 || region.v0 >= region.v1) return mask;
  RTCScene alone = BuildEmbreeScene(impl_->objects, {index});
  ForEachTile(region, [&](int u, int v) {
    alignas(64) RTCRayHit16 rh;
    alignas(64) int valid[16];
    FillPacket(camera, region, u, v, rh, valid);
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    rtcIntersect16(valid, alone, &context, &rh);
    for (int k = 0; k < 16; ++k) {
      if (valid[k] == 0 || rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
      mask[static_cast<std::size_t>(v + k / kTile) * w + (u + k % kTile)] = 1;
    }
  });
  rtcReleaseScene(alone);
  return mask;
}

}  // namespace binpick::datasets
