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

bool StaticFiles::load(std::string_view target, StaticFile& out, std::size_t max_bytes) const {
  if (root_.empty() || target.empty() || target.front() != '/')
    return false;
  if (target.find("..") != std::string_view::npos || target.find('\\') != std::string_view::npos ||
      target.find('\0') != std::string_view::npos || target.find('%') != std::string_view::npos) {
    return false;
  }
  std::string rel(target.substr(1));
  if (rel.empty() || rel.back() == '/')
    rel += "index.html";
  std::filesystem::path path = std::filesystem::path(root_) / rel;
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    path /= "index.html";
  if (!std::filesystem::is_regular_file(path, ec))
    return false;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec || size > max_bytes)
    return false;
  std::ifstream in(path, std::ios::binary);
  if (!in)
    return false;
  out.body.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  out.content_type = mime_type(path.string());
  return true;
}

}  // namespace embody::server
