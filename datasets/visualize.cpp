#include "binpick/datasets/visualize.h"

#include <algorithm>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "binpick/geometry/errors.h"

namespace binpick::datasets {

namespace {

cv::Mat FalseColour(const geometry::DepthImage& depth, double near_m, double far_m) {
  if (near_m <= 0 && far_m <= 0) {
    std::vector<float> valid;
    for (float d : depth.depth) {
      if (d > 0) valid.push_back(d);
    }
    if (!valid.empty()) {
      std::sort(valid.begin(), valid.end());
      near_m = valid[valid.size() / 100];
      far_m = valid[valid.size() * 99 / 100];
    }
    if (!(far_m > near_m)) far_m = near_m + 1.0;
  }
  cv::Mat grey(depth.height, depth.width, CV_8UC1);
  cv::Mat invalid(depth.height, depth.width, CV_8UC1);
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const float d = depth.at(u, v);
      invalid.at<std::uint8_t>(v, u) = d > 0 ? 0 : 255;
      const double t = std::clamp((d - near_m) / (far_m - near_m), 0.0, 1.0);
      grey.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>(255.0 * (1.0 - t));
    }
  }
  cv::Mat colour;
  cv::applyColorMap(grey, colour, cv::COLORMAP_TURBO);
  colour.setTo(cv::Scalar(0, 0, 0), invalid);
  return colour;
}

}  // namespace

void WriteFalseColourDepth(const std::string& path, const geometry::DepthImage& depth,
                           double near_m, double far_m) {
  if (!cv::imwrite(path, FalseColour(depth, near_m, far_m))) throw geometry::GeometryError(path, "cannot write PNG");
}

void WriteDetectionOverlay(const std::string& path, const geometry::DepthImage& depth,
                           const geometry::PinholeIntrinsics& K, const geometry::TriangleMesh& model,
                           const std::vector<OverlayItem>& items) {
  K.Validate();
  if (depth.width != K.width || depth.height != K.height) {
    throw geometry::GeometryError(path, "depth image and intrinsics differ in size");
  }
  // Grey depth underneath, so that the coloured outlines stand out.
  cv::Mat image;
  cv::cvtColor(FalseColour(depth, 0, 0), image, cv::COLOR_BGR2GRAY);
  cv::cvtColor(image, image, cv::COLOR_GRAY2BGR);
  const double scale = std::max(1.0, K.width / 640.0);
  // Drawn worst first, so that the best detection's outline ends on top.
  for (std::size_t k = items.size(); k-- > 0;) {
    const OverlayItem& item = items[k];
    cv::Mat mask = cv::Mat::zeros(K.height, K.width, CV_8UC1);
    bool any = false;
    for (const auto& t : model.triangles) {
      std::vector<cv::Point> polygon;
      for (int c = 0; c < 3; ++c) {
        const Eigen::Vector3d p = item.X_CO * model.vertices[static_cast<std::size_t>(t[c])];
        if (!(p.z() > 1e-6)) break;
        const Eigen::Vector2d uv = K.Project(p);
        polygon.emplace_back(static_cast<int>(std::lround(uv.x())), static_cast<int>(std::lround(uv.y())));
      }
      if (polygon.size() != 3) continue;
      cv::fillConvexPoly(mask, polygon, cv::Scalar(255));
      any = true;
    }
    if (model.triangles.empty()) {
      // A model cloud: splat its points and close the gaps between them.
      for (const auto& x : model.vertices) {
        const Eigen::Vector3d p = item.X_CO * x;
        if (!(p.z() > 1e-6)) continue;
        const Eigen::Vector2d uv = K.Project(p);
        cv::circle(mask, cv::Point(static_cast<int>(std::lround(uv.x())), static_cast<int>(std::lround(uv.y()))),
                   2, cv::Scalar(255), cv::FILLED);
        any = true;
      }
      if (any) cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
    }
    if (!any) continue;
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    if (contours.empty()) continue;
    // Best green, then yellow to red down the list.
    const double t = items.size() > 1 ? static_cast<double>(k) / static_cast<double>(items.size() - 1) : 0.0;
    const cv::Scalar colour(0, 255 * (1.0 - 0.6 * t), 255 * std::min(1.0, 2.0 * t));
    const int thickness = static_cast<int>(std::lround(2 * scale));
    cv::drawContours(image, contours, -1, cv::Scalar(0, 0, 0), thickness + 2, cv::LINE_AA);
    cv::drawContours(image, contours, -1, colour, thickness, cv::LINE_AA);
    const cv::Moments mo = cv::moments(mask, true);
    if (mo.m00 <= 0) continue;
    const cv::Point centre(static_cast<int>(mo.m10 / mo.m00), static_cast<int>(mo.m01 / mo.m00));
    int baseline = 0;
    const double font = 0.45 * scale;
    const cv::Size size = cv::getTextSize(item.label, cv::FONT_HERSHEY_SIMPLEX, font, thickness, &baseline);
    const cv::Point origin(centre.x - size.width / 2, centre.y + size.height / 2);
    cv::rectangle(image, origin + cv::Point(-2, baseline), origin + cv::Point(size.width + 2, -size.height - 2),
                  cv::Scalar(0, 0, 0), cv::FILLED);
    cv::putText(image, item.label, origin, cv::FONT_HERSHEY_SIMPLEX, font, colour, thickness, cv::LINE_AA);
  }
  // The grasps last, over every outline: each box's silhouette (the hull of its corners).
  for (std::size_t k = items.size(); k-- > 0;) {
    const auto& boxes = items[k].grasp_boxes_C;
    std::vector<cv::Point2f> centres;
    for (const geometry::OrientedBox& b : boxes) {
      std::vector<cv::Point2f> corners;
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d local(((c & 1) ? 0.5 : -0.5) * b.size.x(), ((c & 2) ? 0.5 : -0.5) * b.size.y(),
                                    ((c & 4) ? 0.5 : -0.5) * b.size.z());
        const Eigen::Vector3d p = b.X_AB * local;
        if (!(p.z() > 1e-6)) break;
        const Eigen::Vector2d uv = K.Project(p);
        corners.emplace_back(static_cast<float>(uv.x()), static_cast<float>(uv.y()));
      }
      if (corners.size() != 8) continue;
      std::vector<cv::Point2f> hull_f;
      cv::convexHull(corners, hull_f);
      std::vector<cv::Point> hull;
      for (const auto& q : hull_f) hull.emplace_back(static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y)));
      const int thickness = static_cast<int>(std::lround(1.5 * scale));
      cv::polylines(image, std::vector<std::vector<cv::Point>>{hull}, true, cv::Scalar(0, 0, 0), thickness + 2, cv::LINE_AA);
      cv::polylines(image, std::vector<std::vector<cv::Point>>{hull}, true, cv::Scalar(255, 255, 255), thickness, cv::LINE_AA);
      const Eigen::Vector2d c = K.Project(b.X_AB.translation());
      centres.emplace_back(static_cast<float>(c.x()), static_cast<float>(c.y()));
    }
    if (centres.size() >= 2) {
      cv::line(image, centres[0], centres[1], cv::Scalar(255, 255, 255), static_cast<int>(std::lround(scale)), cv::LINE_AA);
    }
  }
  if (!cv::imwrite(path, image)) throw geometry::GeometryError(path, "cannot write PNG");
}

void WriteScoreHeatMap(const std::string& path, const geometry::DepthImage& depth, const ScoreGrid& map,
                       const std::vector<ImageMark>& marks) {
  if (map.scale < 1 || map.score.size() != static_cast<std::size_t>(map.width) * map.height ||
      map.width != (depth.width + map.scale - 1) / map.scale || map.height != (depth.height + map.scale - 1) / map.scale) {
    throw geometry::GeometryError(path, "the score grid does not belong to this depth image");
  }
  cv::Mat image;
  cv::cvtColor(FalseColour(depth, 0, 0), image, cv::COLOR_BGR2GRAY);
  cv::cvtColor(image, image, cv::COLOR_GRAY2BGR);
  cv::Mat score(map.height, map.width, CV_32F);
  for (int v = 0; v < map.height; ++v) {
    for (int u = 0; u < map.width; ++u) score.at<float>(v, u) = map.score[static_cast<std::size_t>(v) * map.width + u];
  }
  cv::Mat full;
  cv::resize(score, full, cv::Size(map.width * map.scale, map.height * map.scale), 0, 0, cv::INTER_LINEAR);
  full = full(cv::Rect(0, 0, depth.width, depth.height));
  cv::Mat score8, heat;
  full.convertTo(score8, CV_8U, 255);
  cv::applyColorMap(score8, heat, cv::COLORMAP_JET);
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const float a = std::clamp(full.at<float>(v, u), 0.0f, 1.0f);
      if (a <= 0.02f) continue;  // The depth shows through where nothing is graspable.
      const float w = 0.35f + 0.5f * a;
      cv::Vec3b& px = image.at<cv::Vec3b>(v, u);
      const cv::Vec3b& h = heat.at<cv::Vec3b>(v, u);
      for (int c = 0; c < 3; ++c) px[c] = static_cast<std::uint8_t>((1 - w) * px[c] + w * h[c]);
    }
  }
  const double scale = std::max(1.0, depth.width / 640.0);
  for (const ImageMark& c : marks) {
    const cv::Point2d centre(c.u, c.v), d(std::cos(c.angle_rad), std::sin(c.angle_rad));
    const double half = 10 * scale;
    cv::line(image, centre - half * d, centre + half * d, cv::Scalar(0, 0, 0), static_cast<int>(std::lround(3 * scale)), cv::LINE_AA);
    cv::line(image, centre - half * d, centre + half * d, cv::Scalar(255, 255, 255), static_cast<int>(std::lround(scale)), cv::LINE_AA);
    cv::circle(image, centre, static_cast<int>(std::lround(2 * scale)), cv::Scalar(255, 255, 255), cv::FILLED, cv::LINE_AA);
  }
  if (!cv::imwrite(path, image)) throw geometry::GeometryError(path, "cannot write PNG");
}

void WriteLabelImage(const std::string& path, const std::vector<std::int32_t>& labels, int width,
                     int height) {
  cv::Mat colour(height, width, CV_8UC3);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const std::int32_t l = labels[static_cast<std::size_t>(v) * width + u];
      cv::Vec3b c(0, 0, 0);
      if (l >= 0) {
        // Golden-ratio hues: neighbours by index get far-apart colours.
        const double hue = std::fmod(l * 0.618033988749895, 1.0) * 180.0;
        cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(hue, 200, 230)), bgr;
        cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
        c = bgr.at<cv::Vec3b>(0, 0);
      } else if (l < -1) {
        c = cv::Vec3b(90, 90, 90);
      }
      colour.at<cv::Vec3b>(v, u) = c;
    }
  }
  if (!cv::imwrite(path, colour)) throw geometry::GeometryError(path, "cannot write PNG");
}

}  // namespace binpick::datasets
