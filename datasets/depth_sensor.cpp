#include "binpick/datasets/depth_sensor.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "binpick/datasets/internal/embree.h"

#include "binpick/geometry/errors.h"
#include "binpick/geometry/parallel.h"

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

// The standard normal's quantiles at (i + 0.5) / 65536: a table lookup per pixel instead of
// Box-Muller's log, sqrt and cos (which cost more than the rest of a pixel's artefacts). The
// noise is then a 16-bit discretisation of the normal distribution, exact in its quantiles.
const std::vector<float>& NormalQuantiles() {
  static const std::vector<float> table = [] {
    constexpr int kN = 1 << 16;
    std::vector<float> t(kN);
    for (int i = 0; i < kN; ++i) {
      const double p = (i + 0.5) / kN;
      double x = 0.0;
      for (int it = 0; it < 50; ++it) {  // Newton on Phi(x) = p.
        const double cdf = 0.5 * std::erfc(-x / std::sqrt(2.0));
        const double pdf = std::exp(-0.5 * x * x) / std::sqrt(2.0 * M_PI);
        const double step = (cdf - p) / pdf;
        x -= step;
        if (std::abs(step) < 1e-12) break;
      }
      t[static_cast<std::size_t>(i)] = static_cast<float>(x);
    }
    return t;
  }();
  return table;
}

float Gaussian(const float* quantiles, std::uint64_t seed, std::uint64_t pixel) {
  return quantiles[SplitMix(seed * 0x632BE59BD9B4E019ull + pixel) >> 48];
}

// The pixel region to trace and how rows are shared between threads.
struct Region {
  int u0 = 0, v0 = 0, u1 = 0, v1 = 0;  // [u0, u1) x [v0, v1)
};

template <class TileFn>
void ForEachTile(const Region& region, TileFn&& tile) {
  const int tiles_v = (region.v1 - region.v0 + kTile - 1) / kTile;
  const int threads = WorkersFor(static_cast<std::size_t>(std::max(tiles_v, 0)));
  const auto work = [&](int t) {
    for (int tv = t; tv < tiles_v; tv += threads) {
      const int v = region.v0 + tv * kTile;
      for (int u = region.u0; u < region.u1; u += kTile) tile(u, v);
    }
  };
  RunWorkers(threads, work);
}

// Calls on_tile(u, v, rayhit, valid) for every 4x4 tile of `region` after tracing its camera
// rays through `scene`.
template <class OnTile>
void TraceRegion(RTCScene scene, const Camera& camera, const Region& region, OnTile&& on_tile);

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

template <class OnTile>
void TraceRegion(RTCScene scene, const Camera& camera, const Region& region, OnTile&& on_tile) {
  ForEachTile(region, [&](int u, int v) {
    alignas(64) RTCRayHit16 rh;
    alignas(64) int valid[16];
    FillPacket(camera, region, u, v, rh, valid);
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    rtcIntersect16(valid, scene, &context, &rh);
    on_tile(u, v, rh, valid);
  });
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
  std::vector<std::int32_t> labels;  // objects[i].label, contiguous for the hot loop.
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
    impl_->labels.push_back(scene[i].label);
  }
  impl_->scene = BuildEmbreeScene(impl_->objects, all);
}

DepthSensor::~DepthSensor() = default;

std::size_t DepthSensor::size() const { return impl_->objects.size(); }

SensorFrame DepthSensor::Render(const Camera& camera, const SensorArtefacts& artefacts) const {
  SensorFrame frame;
  Render(camera, artefacts, frame);
  return frame;
}

void DepthSensor::Render(const Camera& camera, const SensorArtefacts& artefacts,
                         SensorFrame& frame, const RenderOutputs& outputs) const {
  camera.Validate();
  artefacts.Validate();
  const int w = camera.K.width;
  const int h = camera.K.height;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  frame.depth.width = w;
  frame.depth.height = h;
  // Every pixel is written by its tile (in parallel), so the buffers only need the size.
  frame.depth.depth.resize(n);
  const bool want_normals = outputs.normals;
  const bool want_labels = outputs.labels;
  if (want_normals) {
    frame.normals_S.resize(n);
  } else {
    frame.normals_S.clear();
  }
  if (want_labels) {
    frame.labels.resize(n);
  } else {
    frame.labels.clear();
  }
  const Eigen::Matrix3f R_SW = camera.X_WS.linear().transpose().cast<float>();
  const Eigen::Vector3d p_WProjector = camera.X_WS * camera.p_SProjector;
  const float cos_max = static_cast<float>(std::cos(artefacts.max_incidence_deg * M_PI / 180.0));
  const float near = static_cast<float>(camera.near_m);
  const float far = static_cast<float>(camera.far_m);
  const std::int32_t* const labels = impl_->labels.data();
  // Raw pointers for the hot loop: stores through them need no reload of the vectors.
  float* const depth_out = frame.depth.depth.data();
  std::int32_t* const labels_out = frame.labels.data();
  Eigen::Vector3f* const normals_out = frame.normals_S.data();
  const bool grazing = artefacts.max_incidence_deg < 90.0;
  const bool noise = artefacts.noise_sigma_m > 0 || artefacts.noise_sigma_per_m2 > 0;
  const float* const quantiles = NormalQuantiles().data();
  const Region region{0, 0, w, h};
  TraceRegion(impl_->scene, camera, region, [&](int u, int v, RTCRayHit16& rh, const int* valid) {
    // Most tiles of a bin scene see nothing at all (outside the bin's footprint): write them out
    // without the per-hit work.
    bool any_hit = false;
    for (int k = 0; k < 16; ++k) any_hit |= valid[k] != 0 && rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
    if (!any_hit) {
      for (int k = 0; k < 16; ++k) {
        if (valid[k] == 0) continue;
        const std::size_t pixel = static_cast<std::size_t>(v + k / kTile) * w + (u + k % kTile);
        depth_out[pixel] = 0.0f;
        if (want_labels) labels_out[pixel] = -1;
        if (want_normals) normals_out[pixel].setZero();
      }
      return;
    }
    alignas(64) RTCRay16 shadow;
    alignas(64) int shadow_valid[16];
    float z[16];
    for (int k = 0; k < 16; ++k) {
      shadow_valid[k] = 0;
      z[k] = 0.0f;
      if (artefacts.projector_shadow) {
        // An inactive lane still holds a finite, empty ray (tnear past tfar): Embree builds
        // without 16-wide packets (AVX2 machines) trace all sixteen lanes in two halves and
        // check every ray's values, whatever the valid mask says.
        shadow.org_x[k] = shadow.org_y[k] = shadow.org_z[k] = 0.0f;
        shadow.dir_x[k] = shadow.dir_y[k] = 0.0f;
        shadow.dir_z[k] = 1.0f;
        shadow.tnear[k] = 1.0f;
        shadow.tfar[k] = 0.0f;
        shadow.time[k] = 0.0f;
        shadow.mask[k] = 0u;
        shadow.id[k] = static_cast<unsigned>(k);
        shadow.flags[k] = 0;
      }
      if (valid[k] == 0) continue;
      const std::size_t pixel = static_cast<std::size_t>(v + k / kTile) * w + (u + k % kTile);
      depth_out[pixel] = 0.0f;
      if (rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) {
        if (want_labels) labels_out[pixel] = -1;
        if (want_normals) normals_out[pixel].setZero();
        continue;
      }
      // Per-hit work in float: the hit itself is a float from Embree.
      const Eigen::Vector3f d_W(rh.ray.dir_x[k], rh.ray.dir_y[k], rh.ray.dir_z[k]);
      Eigen::Vector3f n_W(rh.hit.Ng_x[k], rh.hit.Ng_y[k], rh.hit.Ng_z[k]);
      n_W.normalize();
      if (n_W.dot(d_W) > 0) n_W = -n_W;  // Face the camera.
      if (want_labels) labels_out[pixel] = labels[rh.hit.geomID[k]];
      if (want_normals) normals_out[pixel] = R_SW * n_W;
      const float t = rh.ray.tfar[k];
      if (t < near || t > far) continue;
      if (grazing && -n_W.dot(d_W) < cos_max * d_W.norm()) continue;
      z[k] = t;
      if (artefacts.projector_shadow) {
        const Eigen::Vector3d p_W = camera.X_WS.translation() + double(t) * d_W.cast<double>();
        const Eigen::Vector3d to_projector = p_WProjector - p_W;
        if (n_W.cast<double>().dot(to_projector) <= 0) {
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
        depth += sigma * Gaussian(quantiles, artefacts.seed, pixel);
      }
      if (artefacts.quantisation_m > 0) {
        depth = std::round(depth / artefacts.quantisation_m) * artefacts.quantisation_m;
      }
      if (depth < camera.near_m || depth > camera.far_m) continue;
      depth_out[pixel] = static_cast<float>(depth);
    }
  });
}

void DepthSensor::TraceBare(const Camera& camera, std::vector<float>& depth) const {
  const int w = camera.K.width;
  const int h = camera.K.height;
  depth.assign(static_cast<std::size_t>(w) * h, 0.0f);
  const Region region{0, 0, w, h};
  TraceRegion(impl_->scene, camera, region, [&](int u, int v, RTCRayHit16& rh, const int* valid) {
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
  TraceRegion(alone, camera, region, [&](int u, int v, RTCRayHit16& rh, const int* valid) {
    for (int k = 0; k < 16; ++k) {
      if (valid[k] == 0 || rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
      mask[static_cast<std::size_t>(v + k / kTile) * w + (u + k % kTile)] = 1;
    }
  });
  rtcReleaseScene(alone);
  return mask;
}

}  // namespace binpick::datasets
