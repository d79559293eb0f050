#include "datasets/visualize.h"

#include <algorithm>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "perception/geometry/errors.h"

namespace binpick::datasets {

void WriteFalseColourDepth(const std::string& path, const geometry::DepthImage& depth,
                           double near_m, double far_m) {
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
  if (!cv::imwrite(path, colour)) throw geometry::GeometryError(path, "cannot write PNG");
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
