#include "net/static_files.h"

#include <filesystem>
#include <fstream>
#include <iterator>

namespace embody::server {

std::string_view mime_type(std::string_view path) {
  const auto dot = path.rfind('.');
  const std::string_view ext = dot == std::string_view::npos ? "" : path.substr(dot);
  if (ext == ".html" || ext == ".htm")
    return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs")
    return "text/javascript; charset=utf-8";
  if (ext == ".css")
    return "text/css; charset=utf-8";
  if (ext == ".json" || ext == ".map")
    return "application/json";
  if (ext == ".wasm")
    return "application/wasm";
  if (ext == ".png")
    return "image/png";
  if (ext == ".jpg" || ext == ".jpeg")
    return "image/jpeg";
  if (ext == ".svg")
    return "image/svg+xml";
  if (ext == ".ico")
    return "image/x-icon";
  if (ext == ".glb")
    return "model/gltf-binary";
  if (ext == ".vrm")
    return "application/octet-stream";
  if (ext == ".txt")
    return "text/plain; charset=utf-8";
  return "application/octet-stream";
}

std::string_view to_string(StaticFileStatus status) {
  switch (status) {
    case StaticFileStatus::kOk:
      return "ok";
    case StaticFileStatus::kNotFound:
      return "not_found";
    case StaticFileStatus::kBadPath:
      return "bad_path";
    case StaticFileStatus::kOutsideRoot:
      return "outside_root";
    case StaticFileStatus::kTooLarge:
      return "too_large";
  }
  return "unknown";
}

namespace {

/// True when `path` is `root` or below it (both real, absolute and normalised).
bool is_within(const std::filesystem::path& path, const std::filesystem::path& root) {
  auto p = path.begin();
  for (auto r = root.begin(); r != root.end(); ++r, ++p) {
    if (r->empty())
      continue;  // a trailing separator
    if (p == path.end() || *p != *r)
      return false;
  }
  return true;
}

std::filesystem::path real_path_of(const std::string& root) {
  std::error_code ec;
  auto real = std::filesystem::canonical(root, ec);
  return ec ? std::filesystem::path{} : real;
}

}  // namespace

StaticFiles::StaticFiles(std::string root) : root_(std::move(root)) {
  if (!root_.empty())
    real_root_ = real_path_of(root_);
}

StaticFileStatus StaticFiles::load(std::string_view target, StaticFile& out,
                                   std::size_t max_bytes) const {
  if (root_.empty() || real_root_.empty() || target.empty() || target.front() != '/')
    return StaticFileStatus::kNotFound;
  if (target.find("..") != std::string_view::npos || target.find('\\') != std::string_view::npos ||
      target.find('\0') != std::string_view::npos || target.find('%') != std::string_view::npos) {
    return StaticFileStatus::kBadPath;
  }
  std::string rel(target.substr(1));
  if (rel.empty() || rel.back() == '/')
    rel += "index.html";
  std::error_code ec;
  std::filesystem::path path = std::filesystem::canonical(real_root_ / rel, ec);
  if (ec)
    return StaticFileStatus::kNotFound;
  if (std::filesystem::is_directory(path, ec)) {
    rel += "/index.html";
    path = std::filesystem::canonical(path / "index.html", ec);
    if (ec)
      return StaticFileStatus::kNotFound;
  }
  // The real path, every link resolved, must stay inside the root's real path.
  if (!is_within(path, real_root_))
    return StaticFileStatus::kOutsideRoot;
  if (!std::filesystem::is_regular_file(path, ec))
    return StaticFileStatus::kNotFound;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec)
    return StaticFileStatus::kNotFound;
  if (size > max_bytes)
    return StaticFileStatus::kTooLarge;
  std::ifstream in(path, std::ios::binary);
  if (!in)
    return StaticFileStatus::kNotFound;
  out.body.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  out.content_type = mime_type(rel);  // the name asked for, not a link's target
  return StaticFileStatus::kOk;
}

}  // namespace embody::server
