#include "io/image_file.hpp"

#include <opencv2/imgcodecs.hpp>

namespace egotrack {

bool try_imwrite(const std::filesystem::path& path, const cv::Mat& image, const std::vector<int>& params) {
  try {
    return cv::imwrite(path.string(), image, params);
  } catch (const cv::Exception&) {
    return false;
  }
}

}  // namespace egotrack
