#include "binpick/grasp/graspability.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include <opencv2/imgproc.hpp>

#include "binpick/module/spec/error.h"
#include "binpick/geometry/parallel.h"

namespace binpick::grasp {
namespace {

using spec::SpecError;

constexpr float kFree = 1e3f;  // Depth given to unmeasured pixels: far behind everything.
// Beyond the image nothing is known: a finger or palm reaching there collides (depth 0, at the
// camera). The contact window then sees "part" there too, but it never reaches beyond the image
// without a finger window (the same rows, further out) doing so, so such a position is refused.
constexpr float kBlocked = 0.0f;

void CheckInput(const geometry::DepthImage& depth, const geometry::PinholeIntrinsics& K) {
  try {
    K.Validate();
  } catch (const std::exception& e) {
    throw SpecError("intrinsics", e.what());
  }
  if (depth.width != K.width || depth.height != K.height ||
      depth.depth.size() != static_cast<std::size_t>(depth.width) * depth.height) {
    throw SpecError("depth", "image is " + std::to_string(depth.width) + "x" + std::to_string(depth.height) +
                                 ", the intrinsics say " + std::to_string(K.width) + "x" + std::to_string(K.height));
  }
}

// Parameters, gripper (its fields named "gripper.<field>") and image.
template <class Gripper>
void CheckInputs(const geometry::DepthImage& depth, const geometry::PinholeIntrinsics& K, const Gripper& g,
                 const GraspabilityParams& p) {
  p.Validate();
  try {
    g.Validate();
  } catch (const SpecError& e) {
    throw e.Under("gripper");
  }
  CheckInput(depth, K);
}

// Image pixels per map pixel: the most whose map pixel stays within map_pixel_m at the
// median measured depth of the region of interest (image pixels), at least 2, at most 8.
int MapScale(const geometry::DepthImage& depth, const geometry::PinholeIntrinsics& K, const GraspabilityParams& p) {
  const bool whole = p.roi_u0 == 0 && p.roi_v0 == 0 && p.roi_u1 == 0 && p.roi_v1 == 0;
  const int u0 = whole ? 0 : p.roi_u0, v0 = whole ? 0 : p.roi_v0;
  const int u1 = whole ? depth.width : p.roi_u1, v1 = whole ? depth.height : p.roi_v1;
  std::vector<float> d;
  for (int v = v0; v < v1; v += 8) {
    for (int u = u0; u < u1; u += 8) {
      const float z = depth.at(u, v);
      if (std::isfinite(z) && z > 0) d.push_back(z);
    }
  }
  if (d.empty()) return 2;
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  const double pixel_m = d[d.size() / 2] / K.fx;
  return std::clamp(static_cast<int>(p.map_pixel_m / pixel_m), 2, 8);
}

// Reduced resolution, each s x s block's nearest measured depth (kFree when none).
cv::Mat BlockNearest(const geometry::DepthImage& depth, int s) {
  const int w = (depth.width + s - 1) / s, h = (depth.height + s - 1) / s;
  cv::Mat out(h, w, CV_32F, cv::Scalar(kFree));
  for (int v = 0; v < depth.height; ++v) {
    float* row = out.ptr<float>(v / s);
    for (int u = 0; u < depth.width; ++u) {
      const float d = depth.at(u, v);
      if (std::isfinite(d) && d > 0) row[u / s] = std::min(row[u / s], d);
    }
  }
  return out;
}

// A map pixel's centre in image pixels.
double ImageCoordinate(int map_coordinate, int s) { return s * map_coordinate + 0.5 * (s - 1); }

// The region of interest in map pixels.
cv::Rect MapRoi(const GraspabilityParams& p, const geometry::PinholeIntrinsics& K, cv::Size map, int s) {
  if (p.roi_u0 == 0 && p.roi_v0 == 0 && p.roi_u1 == 0 && p.roi_v1 == 0) return {0, 0, map.width, map.height};
  if (p.roi_u0 < 0 || p.roi_v0 < 0 || p.roi_u1 > K.width || p.roi_v1 > K.height || p.roi_u0 >= p.roi_u1 ||
      p.roi_v0 >= p.roi_v1) {
    throw SpecError("roi", "must be inside the " + std::to_string(K.width) + "x" + std::to_string(K.height) +
                               " image and not empty, is [" + std::to_string(p.roi_u0) + ", " + std::to_string(p.roi_u1) +
                               ") x [" + std::to_string(p.roi_v0) + ", " + std::to_string(p.roi_v1) + ")");
  }
  const int u0 = p.roi_u0 / s, v0 = p.roi_v0 / s;
  return {u0, v0, std::min(map.width, (p.roi_u1 + s - 1) / s) - u0, std::min(map.height, (p.roi_v1 + s - 1) / s) - v0};
}

// The depth of the scene's top in `roi`: the 0.2th percentile of the measured depths (a few
// stray pixels do not set it); 0 when none.
float SceneTop(const cv::Mat& half, const cv::Rect& roi) {
  std::vector<float> d;
  for (int v = roi.y; v < roi.y + roi.height; ++v) {
    const float* row = half.ptr<float>(v);
    for (int u = roi.x; u < roi.x + roi.width; ++u) {
      if (row[u] < kFree) d.push_back(row[u]);
    }
  }
  if (d.empty()) return 0;
  const std::size_t k = d.size() / 500;
  std::nth_element(d.begin(), d.begin() + static_cast<long>(k), d.end());
  return d[k];
}

int OddPixels(double metres, double metres_per_px) {
  const int n = std::max(1, static_cast<int>(std::lround(metres / metres_per_px)));
  return n % 2 == 1 ? n : n + 1;
}

// The rotation of the map by -angle about its centre into a canvas that holds all of it, so
// that the direction (cos angle, sin angle) runs along the canvas rows.
struct Rotation {
  cv::Mat forward;  // Map -> canvas (2 x 3).
  cv::Mat inverse;  // Canvas -> map.
  cv::Size canvas;
};

Rotation MakeRotation(cv::Size map, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  Rotation r;
  r.canvas = cv::Size(static_cast<int>(std::ceil(std::abs(map.width * c) + std::abs(map.height * s))),
                      static_cast<int>(std::ceil(std::abs(map.width * s) + std::abs(map.height * c))));
  const double mx = (map.width - 1) / 2.0, my = (map.height - 1) / 2.0;
  const double cx = (r.canvas.width - 1) / 2.0, cy = (r.canvas.height - 1) / 2.0;
  // q = R(-angle) (p - m) + c.
  r.forward = (cv::Mat_<double>(2, 3) << c, s, cx - (c * mx + s * my), -s, c, cy - (-s * mx + c * my));
  cv::invertAffineTransform(r.forward, r.inverse);
  return r;
}

// Template sizes in map pixels.
struct Windows {
  int opening = 1, finger_t = 1, finger_w = 1, palm_x = 1, palm_y = 1;
  int shift = 1;  // From the centre to each finger's centre along the rows.
};

Windows MakeWindows(const ParallelGripper& g, double metres_per_px) {
  Windows w;
  w.opening = OddPixels(g.stroke_m, metres_per_px);
  w.finger_t = OddPixels(g.finger_thickness_m, metres_per_px);
  w.finger_w = OddPixels(g.finger_width_m, metres_per_px);
  w.palm_x = OddPixels(g.palm_size_m.x(), metres_per_px);
  w.palm_y = OddPixels(g.palm_size_m.y(), metres_per_px);
  w.shift = (w.opening + w.finger_t) / 2;
  return w;
}

// The window minima one orientation needs, in canvas pixels: between the fingers, over either
// finger footprint (the nearer of the two), over the palm.
struct Minima {
  cv::Mat contact, fingers, palm;
};

// Per canvas pixel, the deepest fingertip level (index into `levels`) at which the grasp works,
// or -1: the contact window reaches above level - grip, neither finger window reaches the level,
// the palm window does not reach level - finger length.
cv::Mat GraspableLevel(const Minima& m, const std::vector<float>& levels, float grip, float finger_length) {
  cv::Mat out(m.contact.size(), CV_8S, cv::Scalar(-1));
  const int last = static_cast<int>(levels.size()) - 1;
  for (int v = 0; v < out.rows; ++v) {
    const float* c = m.contact.ptr<float>(v);
    const float* f = m.fingers.ptr<float>(v);
    const float* p = m.palm.ptr<float>(v);
    auto* o = out.ptr<std::int8_t>(v);
    for (int u = 0; u < out.cols; ++u) {
      // Levels ascend: the tips may go as deep as the fingers and palm allow, and must go at
      // least grip below the part's top.
      const float upper = std::min(f[u], p[u] + finger_length);  // Level < upper.
      const float lower = c[u] + grip;                           // Level >= lower.
      if (!(upper > lower)) continue;
      for (int l = last; l >= 0; --l) {
        const float d = levels[static_cast<std::size_t>(l)];
        if (d < lower) break;
        if (c[u] <= d - grip && f[u] > d && p[u] > d - finger_length) {
          o[u] = static_cast<std::int8_t>(l);
          break;
        }
      }
    }
  }
  return out;
}

// Fast: each window's minimum is one erosion with a rectangle.
Minima ErodedMinima(const cv::Mat& canvas, const Windows& w) {
  Minima m;
  cv::erode(canvas, m.contact, cv::getStructuringElement(cv::MORPH_RECT, {w.opening, w.finger_w}), {-1, -1}, 1,
            cv::BORDER_CONSTANT, cv::Scalar(kBlocked));
  cv::Mat finger;
  cv::erode(canvas, finger, cv::getStructuringElement(cv::MORPH_RECT, {w.finger_t, w.finger_w}), {-1, -1}, 1,
            cv::BORDER_CONSTANT, cv::Scalar(kBlocked));
  // min(finger(u - shift), finger(u + shift)), blocked beyond the canvas.
  m.fingers = cv::Mat(canvas.size(), CV_32F, cv::Scalar(kBlocked));
  for (int v = 0; v < canvas.rows; ++v) {
    const float* f = finger.ptr<float>(v);
    float* o = m.fingers.ptr<float>(v);
    for (int u = 0; u < canvas.cols; ++u) {
      const float left = u - w.shift >= 0 ? f[u - w.shift] : kBlocked;
      const float right = u + w.shift < canvas.cols ? f[u + w.shift] : kBlocked;
      o[u] = std::min(left, right);
    }
  }
  cv::erode(canvas, m.palm, cv::getStructuringElement(cv::MORPH_RECT, {w.palm_x, w.palm_y}), {-1, -1}, 1,
            cv::BORDER_CONSTANT, cv::Scalar(kBlocked));
  return m;
}

struct Prepared {
  int scale = 2;  // Image pixels per map pixel.
  cv::Mat half;   // The reduced depth map.
  cv::Rect roi;
  float top = 0;
  double metres_per_px = 0;
  std::vector<float> levels;
  float grip = 0;
};

Prepared Prepare(const geometry::DepthImage& depth, const geometry::PinholeIntrinsics& K, const ParallelGripper& g,
                 const GraspabilityParams& p) {
  Prepared out;
  out.scale = MapScale(depth, K, p);
  out.half = BlockNearest(depth, out.scale);
  out.roi = MapRoi(p, K, out.half.size(), out.scale);
  out.top = SceneTop(out.half, out.roi);
  if (out.top <= 0) return out;
  out.metres_per_px = out.scale * out.top / K.fx;
  out.grip = static_cast<float>(p.grip_depth_m > 0 ? p.grip_depth_m : g.pad_length_m);
  for (int l = 0; l < p.layers; ++l) out.levels.push_back(out.top + out.grip + static_cast<float>(l * p.layer_step_m));
  return out;
}

// One orientation: the smoothed graspable map and the level index, both in map pixels.
// `canvas`: the rotated map, kBlocked beyond the image.
using LevelFn = std::function<cv::Mat(const cv::Mat& canvas)>;

void Orientation(const Prepared& prep, double angle, double sigma_px, const LevelFn& level_of, cv::Mat& score,
                 cv::Mat& level) {
  const Rotation r = MakeRotation(prep.half.size(), angle);
  cv::Mat canvas;
  cv::warpAffine(prep.half, canvas, r.forward, r.canvas, cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(kBlocked));
  const cv::Mat lv = level_of(canvas);
  // Blurred in float (OpenCV's 8-bit Gaussian is slower at this kernel size), warped back and
  // combined in 8 bits (1/255 steps are finer than the map needs).
  cv::Mat graspable;
  cv::compare(lv, 0, graspable, cv::CMP_GE);
  graspable.convertTo(graspable, CV_32F, 1.0 / 255);
  cv::GaussianBlur(graspable, graspable, cv::Size(0, 0), sigma_px);
  graspable.convertTo(graspable, CV_8U, 255);
  cv::warpAffine(graspable, score, r.inverse, prep.half.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::warpAffine(lv, level, r.inverse, prep.half.size(), cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(-1));
}

// The part's extent along the closing line through a candidate, plus clearance, at most the
// stroke: the opening to close from.
double Opening(const Prepared& prep, const ParallelGripper& g, double mu, double mv, double angle, float level) {
  const double c = std::cos(angle), s = std::sin(angle);
  const double half_stroke_px = 0.5 * g.stroke_m / prep.metres_per_px;
  double lo = 0, hi = 0;
  bool any = false;
  for (double t = -half_stroke_px; t <= half_stroke_px; t += 0.5) {
    const int u = static_cast<int>(std::lround(mu + t * c)), v = static_cast<int>(std::lround(mv + t * s));
    if (u < 0 || v < 0 || u >= prep.half.cols || v >= prep.half.rows) continue;
    if (prep.half.at<float>(v, u) <= level - prep.grip) {
      if (!any) lo = t;
      hi = t;
      any = true;
    }
  }
  const double extent = any ? (hi - lo + 1) * prep.metres_per_px : 0.0;
  return std::clamp(extent + 2 * g.clearance_m, g.min_opening_m, g.stroke_m);
}

// Local maxima of the score (at least `spacing_px` apart, best first) above min_score.
std::vector<cv::Point> Peaks(const cv::Mat& score, const cv::Rect& roi, double spacing_px, double min_score,
                             int max_count) {
  const int r = std::max(1, static_cast<int>(std::lround(spacing_px / 2)));
  cv::Mat dilated;
  cv::dilate(score, dilated, cv::getStructuringElement(cv::MORPH_RECT, {2 * r + 1, 2 * r + 1}));
  std::vector<std::pair<float, cv::Point>> peaks;
  for (int v = roi.y; v < roi.y + roi.height; ++v) {
    const float* s = score.ptr<float>(v);
    const float* d = dilated.ptr<float>(v);
    for (int u = roi.x; u < roi.x + roi.width; ++u) {
      if (s[u] >= min_score && s[u] >= d[u]) peaks.push_back({s[u], {u, v}});
    }
  }
  std::sort(peaks.begin(), peaks.end(), [](const auto& a, const auto& b) {
    if (a.first != b.first) return a.first > b.first;
    return a.second.y != b.second.y ? a.second.y < b.second.y : a.second.x < b.second.x;
  });
  std::vector<cv::Point> out;
  for (const auto& [value, p] : peaks) {
    if (static_cast<int>(out.size()) >= max_count) break;
    const bool near = std::any_of(out.begin(), out.end(), [&](const cv::Point& q) {
      return std::hypot(p.x - q.x, p.y - q.y) < spacing_px;
    });
    if (!near) out.push_back(p);
  }
  return out;
}

GraspabilityMap ParallelMap(const geometry::DepthImage& depth, const geometry::PinholeIntrinsics& K,
                            const ParallelGripper& g, const GraspabilityParams& p, bool baseline) {
  CheckInputs(depth, K, g, p);
  const Prepared prep = Prepare(depth, K, g, p);
  GraspabilityMap out;
  out.width = prep.half.cols;
  out.height = prep.half.rows;
  out.scale = prep.scale;
  out.score.assign(static_cast<std::size_t>(out.width) * out.height, 0.0f);
  out.orientation.assign(out.score.size(), 0);
  if (prep.top <= 0) return out;
  const Windows w = MakeWindows(g, prep.metres_per_px);
  const float finger_length = static_cast<float>(g.finger_length_m);
  const LevelFn fast = [&](const cv::Mat& canvas) {
    return GraspableLevel(ErodedMinima(canvas, w), prep.levels, prep.grip, finger_length);
  };
  // Domae's way: per level, binarise and convolve each template (filter2D); a window is
  // reached when its count is non-zero.
  const LevelFn slow = [&](const cv::Mat& canvas) {
    cv::Mat out_level(canvas.size(), CV_8S, cv::Scalar(-1));
    const cv::Mat contact_k = cv::Mat::ones(w.finger_w, w.opening, CV_32F);
    cv::Mat finger_k = cv::Mat::zeros(w.finger_w, 2 * w.shift + w.finger_t, CV_32F);
    finger_k(cv::Rect(0, 0, w.finger_t, w.finger_w)) = 1.0f;
    finger_k(cv::Rect(2 * w.shift, 0, w.finger_t, w.finger_w)) = 1.0f;
    const cv::Mat palm_k = cv::Mat::ones(w.palm_y, w.palm_x, CV_32F);
    for (std::size_t l = 0; l < prep.levels.size(); ++l) {
      const float d = prep.levels[l];
      cv::Mat tc, tf, tp, cc, cf, cp;
      cv::threshold(canvas, tc, d - prep.grip, 1.0, cv::THRESH_BINARY_INV);  // 1 where depth <= level.
      cv::threshold(canvas, tf, d, 1.0, cv::THRESH_BINARY_INV);
      cv::threshold(canvas, tp, d - finger_length, 1.0, cv::THRESH_BINARY_INV);
      // Beyond the canvas everything is reached (1), as kBlocked says.
      cv::Mat tc_pad, tf_pad, tp_pad;
      cv::copyMakeBorder(tc, tc_pad, contact_k.rows, contact_k.rows, contact_k.cols, contact_k.cols, cv::BORDER_CONSTANT, 1.0);
      cv::filter2D(tc_pad, cc, CV_32F, contact_k, {-1, -1}, 0, cv::BORDER_CONSTANT);
      cc = cc(cv::Rect(contact_k.cols, contact_k.rows, canvas.cols, canvas.rows));
      cv::copyMakeBorder(tf, tf_pad, finger_k.rows, finger_k.rows, finger_k.cols, finger_k.cols, cv::BORDER_CONSTANT, 1.0);
      cv::copyMakeBorder(tp, tp_pad, palm_k.rows, palm_k.rows, palm_k.cols, palm_k.cols, cv::BORDER_CONSTANT, 1.0);
      cv::filter2D(tf_pad, cf, CV_32F, finger_k, {-1, -1}, 0, cv::BORDER_CONSTANT);
      cv::filter2D(tp_pad, cp, CV_32F, palm_k, {-1, -1}, 0, cv::BORDER_CONSTANT);
      cf = cf(cv::Rect(finger_k.cols, finger_k.rows, canvas.cols, canvas.rows));
      cp = cp(cv::Rect(palm_k.cols, palm_k.rows, canvas.cols, canvas.rows));
      for (int v = 0; v < canvas.rows; ++v) {
        for (int u = 0; u < canvas.cols; ++u) {
          if (cc.at<float>(v, u) > 0.5f && cf.at<float>(v, u) < 0.5f && cp.at<float>(v, u) < 0.5f) {
            out_level.at<std::int8_t>(v, u) = static_cast<std::int8_t>(l);
          }
        }
      }
    }
    return out_level;
  };
  const double sigma_px = std::max(0.5, p.smoothing_sigma_m / prep.metres_per_px);
  std::vector<cv::Mat> scores(static_cast<std::size_t>(p.orientations)), levels(scores.size());
  ParallelFor(static_cast<std::size_t>(p.orientations), [&](std::size_t k) {
    Orientation(prep, M_PI * static_cast<double>(k) / p.orientations, sigma_px, baseline ? slow : fast, scores[k], levels[k]);
  });
  cv::Mat best8(prep.half.size(), CV_8U, cv::Scalar(0));
  cv::Mat best_k(prep.half.size(), CV_8U, cv::Scalar(0));
  for (int k = 0; k < p.orientations; ++k) {
    const cv::Mat& s = scores[static_cast<std::size_t>(k)];
    for (int v = 0; v < s.rows; ++v) {
      const std::uint8_t* sr = s.ptr<std::uint8_t>(v);
      std::uint8_t* br = best8.ptr<std::uint8_t>(v);
      std::uint8_t* kr = best_k.ptr<std::uint8_t>(v);
      for (int u = 0; u < s.cols; ++u) {
        if (sr[u] > br[u]) {
          br[u] = sr[u];
          kr[u] = static_cast<std::uint8_t>(k);
        }
      }
    }
  }
  cv::Mat best;
  best8.convertTo(best, CV_32F, 1.0 / 255);
  out.by_orientation.resize(scores.size());
  for (std::size_t k = 0; k < scores.size(); ++k) {
    const cv::Mat& m = scores[k];
    out.by_orientation[k].assign(m.datastart, m.dataend);  // Continuous CV_8U, map-sized.
  }
  for (int v = 0; v < out.height; ++v) {
    for (int u = 0; u < out.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * out.width + u;
      out.score[i] = std::clamp(best.at<float>(v, u), 0.0f, 1.0f);
      out.orientation[i] = best_k.at<std::uint8_t>(v, u);
    }
  }
  for (const cv::Point& q : Peaks(best, prep.roi, p.candidate_spacing_m / prep.metres_per_px, p.min_score, p.max_candidates)) {
    const int k = best_k.at<std::uint8_t>(q.y, q.x);
    const int l = levels[static_cast<std::size_t>(k)].at<std::int8_t>(q.y, q.x);
    if (l < 0) continue;  // The peak of a smoothed region whose own pixel is not graspable.
    GraspCandidate c;
    c.angle_rad = M_PI * k / p.orientations;
    c.u = ImageCoordinate(q.x, prep.scale);
    c.v = ImageCoordinate(q.y, prep.scale);
    c.score = best.at<float>(q.y, q.x);
    c.tip_depth_m = prep.levels[static_cast<std::size_t>(l)];
    c.opening_m = Opening(prep, g, q.x, q.y, c.angle_rad, prep.levels[static_cast<std::size_t>(l)]);
    // TCP half a pad above the tips, on the pixel's ray; z along the optical axis.
    const double z_tcp = c.tip_depth_m - 0.5 * g.pad_length_m;
    c.X_SG.translation() = K.Unproject(c.u, c.v, z_tcp);
    const Eigen::Vector3d x(std::cos(c.angle_rad), std::sin(c.angle_rad), 0.0);
    const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
    c.X_SG.linear().col(0) = x;
    c.X_SG.linear().col(1) = z.cross(x);
    c.X_SG.linear().col(2) = z;
    out.candidates.push_back(c);
  }
  return out;
}


GraspabilityMap SuctionMap(const geometry::DepthImage& depth, const geometry::PinholeIntrinsics& K,
                           const SuctionGripper& g, const GraspabilityParams& p) {
  CheckInputs(depth, K, g, p);
  const int scale = MapScale(depth, K, p);
  const cv::Mat half = BlockNearest(depth, scale);
  const cv::Rect roi = MapRoi(p, K, half.size(), scale);
  const float top = SceneTop(half, roi);
  GraspabilityMap out;
  out.width = half.cols;
  out.height = half.rows;
  out.scale = scale;
  out.score.assign(static_cast<std::size_t>(out.width) * out.height, 0.0f);
  out.orientation.assign(out.score.size(), 0);
  if (top <= 0) return out;
  const double mpp = scale * top / K.fx;
  const int k = OddPixels(g.min_flat_patch_m, mpp);
  const int r = k / 2;
  // Per-pixel moments of the measured depth, then their sums over the k x k patch.
  cv::Mat valid(half.size(), CV_32F), z(half.size(), CV_32F), z2(half.size(), CV_32F), uz(half.size(), CV_32F),
      vz(half.size(), CV_32F);
  for (int v = 0; v < half.rows; ++v) {
    for (int u = 0; u < half.cols; ++u) {
      const float d = half.at<float>(v, u);
      const bool ok = d < kFree;
      // Depth relative to the scene top keeps the float sums well conditioned.
      const float e = ok ? d - top : 0.0f;
      valid.at<float>(v, u) = ok ? 1.0f : 0.0f;
      z.at<float>(v, u) = e;
      z2.at<float>(v, u) = e * e;
      uz.at<float>(v, u) = static_cast<float>(u) * e;
      vz.at<float>(v, u) = static_cast<float>(v) * e;
    }
  }
  const auto box = [&](const cv::Mat& in) {
    cv::Mat sum;
    cv::boxFilter(in, sum, CV_32F, {k, k}, {-1, -1}, false, cv::BORDER_CONSTANT);
    return sum;
  };
  const cv::Mat n = box(valid), s1 = box(z), s2 = box(z2), su = box(uz), sv = box(vz);
  cv::Mat body;
  const int kb = OddPixels(g.body_diameter_m, mpp);
  cv::erode(half, body, cv::getStructuringElement(cv::MORPH_RECT, {kb, kb}), {-1, -1}, 1, cv::BORDER_CONSTANT,
            cv::Scalar(kFree));
  const double full = static_cast<double>(k) * k;
  const double sum_d2 = k * (r * (r + 1.0) * (2 * r + 1.0) / 3.0);  // Sum of du^2 over the patch.
  const double max_tilt = std::tan(g.max_tilt_deg * M_PI / 180.0);
  cv::Mat raw(half.size(), CV_32F, cv::Scalar(0)), gx_map(half.size(), CV_32F, cv::Scalar(0)),
      gy_map(half.size(), CV_32F, cv::Scalar(0));
  for (int v = 0; v < half.rows; ++v) {
    for (int u = 0; u < half.cols; ++u) {
      if (!roi.contains({u, v})) continue;
      // At least 90% of the patch measured (structured light leaves a few holes on any face).
      const double count = n.at<float>(v, u);
      if (count < 0.9 * full) continue;
      const double a = s1.at<float>(v, u) / count;
      const double b = (su.at<float>(v, u) - u * static_cast<double>(s1.at<float>(v, u))) / sum_d2;
      const double c = (sv.at<float>(v, u) - v * static_cast<double>(s1.at<float>(v, u))) / sum_d2;
      const double var = s2.at<float>(v, u) / count - a * a - (b * b + c * c) * sum_d2 / full;
      const double residual = std::sqrt(std::max(0.0, var));
      const double lip = top + a;
      if (lip >= top + p.layers * p.layer_step_m) continue;  // Deeper than the layers reach.
      // Surface slopes dz/dx, dz/dy from the image slopes (per full-resolution pixel): with
      // x = (u - cx) z / fx, dx/du = (z + (u - cx) dz/du) / fx.
      const double bu = b / scale, cv_ = c / scale, uf = ImageCoordinate(u, scale), vf = ImageCoordinate(v, scale);
      const double gx = bu * K.fx / (lip + (uf - K.cx) * bu), gy = cv_ * K.fy / (lip + (vf - K.cy) * cv_);
      if (std::hypot(gx, gy) > max_tilt) continue;
      if (body.at<float>(v, u) < lip - g.bellows_length_m) continue;  // The body would hit it.
      if (residual > g.flatness_m) continue;
      raw.at<float>(v, u) = static_cast<float>(1.0 - residual / g.flatness_m);
      gx_map.at<float>(v, u) = static_cast<float>(gx);
      gy_map.at<float>(v, u) = static_cast<float>(gy);
    }
  }
  cv::Mat smooth;
  // Half the parallel gripper's smoothing: a cup's tolerance to a missed centre is about its
  // patch's margin, smaller than a parallel gripper's along its open fingers.
  cv::GaussianBlur(raw, smooth, cv::Size(0, 0), std::max(0.5, 0.5 * p.smoothing_sigma_m / mpp));
  for (int v = 0; v < out.height; ++v) {
    for (int u = 0; u < out.width; ++u) {
      out.score[static_cast<std::size_t>(v) * out.width + u] = std::clamp(smooth.at<float>(v, u), 0.0f, 1.0f);
    }
  }
  for (const cv::Point& q : Peaks(smooth, roi, p.candidate_spacing_m / mpp, p.min_score, p.max_candidates)) {
    if (raw.at<float>(q.y, q.x) <= 0) continue;
    GraspCandidate c;
    c.u = ImageCoordinate(q.x, scale);
    c.v = ImageCoordinate(q.y, scale);
    c.score = smooth.at<float>(q.y, q.x);
    c.tip_depth_m = top + s1.at<float>(q.y, q.x) / n.at<float>(q.y, q.x);
    c.X_SG.translation() = K.Unproject(c.u, c.v, c.tip_depth_m);
    // Plane z = a + gx x + gy y: the cup approaches against its normal (gx, gy, -1).
    const Eigen::Vector3d approach =
        Eigen::Vector3d(-gx_map.at<float>(q.y, q.x), -gy_map.at<float>(q.y, q.x), 1.0).normalized();
    const Eigen::Vector3d x = (Eigen::Vector3d::UnitX() - approach.x() * approach).normalized();
    c.X_SG.linear().col(0) = x;
    c.X_SG.linear().col(1) = approach.cross(x);
    c.X_SG.linear().col(2) = approach;
    out.candidates.push_back(c);
  }
  return out;
}

}  // namespace

double MapScoreAt(const GraspabilityMap& map, const geometry::PinholeIntrinsics& K, const Eigen::Isometry3d& X_SG) {
  const Eigen::Vector3d p = X_SG.translation();
  if (!(p.allFinite() && p.z() > 0) || map.width <= 0 || map.height <= 0) return 0.0;
  const double u = K.fx * p.x() / p.z() + K.cx, v = K.fy * p.y() / p.z() + K.cy;
  const int mu = static_cast<int>(std::floor(u / map.scale)), mv = static_cast<int>(std::floor(v / map.scale));
  if (mu < 0 || mv < 0 || mu >= map.width || mv >= map.height) return 0.0;
  const std::size_t i = static_cast<std::size_t>(mv) * map.width + mu;
  const Eigen::Vector3d x = X_SG.linear().col(0);
  if (map.by_orientation.empty() || std::hypot(x.x(), x.y()) < 1e-6) return map.score[i];
  const auto n = static_cast<int>(map.by_orientation.size());
  double angle = std::atan2(x.y(), x.x());
  if (angle < 0) angle += M_PI;
  const int k = static_cast<int>(std::lround(angle / (M_PI / n))) % n;
  return map.by_orientation[static_cast<std::size_t>(k)][i] / 255.0;
}

void GraspabilityParams::Validate() const {
  const auto bad = [](const char* field, const std::string& what) { throw SpecError(field, what); };
  if (orientations < 1 || orientations > 180) bad("orientations", "must be in [1, 180]");
  if (layers < 1 || layers > 100) bad("layers", "must be in [1, 100]");
  if (!(layer_step_m > 0 && std::isfinite(layer_step_m))) bad("layer_step_m", "must be positive");
  if (!(grip_depth_m >= 0 && std::isfinite(grip_depth_m))) bad("grip_depth_m", "must be >= 0");
  if (!(smoothing_sigma_m > 0 && std::isfinite(smoothing_sigma_m))) bad("smoothing_sigma_m", "must be positive");
  if (!(map_pixel_m > 0 && std::isfinite(map_pixel_m))) bad("map_pixel_m", "must be positive");
  if (max_candidates < 0) bad("max_candidates", "must be >= 0");
  if (!(candidate_spacing_m > 0 && std::isfinite(candidate_spacing_m))) bad("candidate_spacing_m", "must be positive");
  if (!(min_score >= 0 && min_score <= 1)) bad("min_score", "must be in [0, 1]");
}

GraspabilityMap EvaluateGraspability(const geometry::DepthImage& depth, const geometry::PinholeIntrinsics& K,
                                     const ParallelGripper& gripper, const GraspabilityParams& params) {
  return ParallelMap(depth, K, gripper, params, false);
}

GraspabilityMap EvaluateGraspability(const geometry::DepthImage& depth, const geometry::PinholeIntrinsics& K,
                                     const SuctionGripper& gripper, const GraspabilityParams& params) {
  return SuctionMap(depth, K, gripper, params);
}

GraspabilityMap EvaluateGraspabilityBaseline(const geometry::DepthImage& depth, const geometry::PinholeIntrinsics& K,
                                             const ParallelGripper& gripper, const GraspabilityParams& params) {
  return ParallelMap(depth, K, gripper, params, true);
}

}  // namespace binpick::grasp
