// Static files for `/` (the web viewer's build, clients/web/dist). Paths are resolved inside the
// root only: "..", backslashes, NUL and percent-encoded separators are refused.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace embody::server {

struct StaticFile {
  std::string body;
  std::string_view content_type;
};

class StaticFiles {
 public:
  explicit StaticFiles(std::string root) : root_(std::move(root)) {}
  bool enabled() const { return !root_.empty(); }
  /// `target` is the request path without the query. `/` and directories serve index.html.
  /// False when refused or missing (404). Files above max_bytes are refused.
  bool load(std::string_view target, StaticFile& out, std::size_t max_bytes = 32u << 20) const;

 private:
  std::string root_;
};

std::string_view mime_type(std::string_view path);

}  // namespace embody::server
