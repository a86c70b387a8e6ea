#include "io/image_file.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <string_view>

#include <opencv2/imgcodecs.hpp>

namespace egotrack {

bool try_imwrite(const std::filesystem::path& path, const cv::Mat& image, const std::vector<int>& params) {
  try {
    return cv::imwrite(path.string(), image, params);
  } catch (const cv::Exception&) {
    return false;
  }
}

std::optional<std::string> image_file_problem(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::string("cannot open: ") + std::strerror(errno);
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const bool jpeg = ext == ".jpg" || ext == ".jpeg";
  const bool png = ext == ".png";
  if (!jpeg && !png) return std::nullopt;
  // Only a file that starts as its format does can be "cut short"; anything else is left to
  // the decoder ("not an image").
  char head[8] = {};
  in.read(head, sizeof head);
  const std::string_view h(head, static_cast<std::size_t>(in.gcount()));
  if (jpeg && h.substr(0, 2) != "\xFF\xD8") return std::nullopt;
  if (png && h.substr(0, 4) != "\x89PNG") return std::nullopt;
  in.clear();
  // Writers may pad after the end marker; 1 KiB of tail is plenty.
  constexpr std::streamoff kTail = 1024;
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size <= 0) return std::string("empty file");
  const std::streamoff start = std::max<std::streamoff>(0, size - kTail);
  in.seekg(start);
  std::string tail(static_cast<std::size_t>(size - start), '\0');
  in.read(tail.data(), static_cast<std::streamsize>(tail.size()));
  if (!in) return std::string("cannot read: ") + std::strerror(errno);
  if (jpeg && tail.find("\xFF\xD9") == std::string::npos) return std::string("truncated JPEG data (no end-of-image marker)");
  if (png && tail.find("IEND") == std::string::npos) return std::string("truncated PNG data (no IEND chunk)");
  return std::nullopt;
}

}  // namespace egotrack
