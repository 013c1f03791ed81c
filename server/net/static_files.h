// Static files for `/` (the web viewer's build, clients/web/dist). Paths are resolved inside the
// root only: "..", backslashes, NUL and percent-escapes are refused in the request, and the file's
// real path (symbolic links resolved, as realpath does) must lie inside the root's real path, so
// a link inside the root that points outside it is never followed. The check runs per request, on
// the path as it is now: links created or changed after start-up are covered as well, which a
// scan of the root at start-up could not promise.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace embody::server {

struct StaticFile {
  std::string body;
  std::string_view content_type;
};

enum class StaticFileStatus : std::uint8_t {
  kOk = 0,
  kNotFound,     ///< no such regular file under the root (or no root configured)
  kBadPath,      ///< the request path has "..", a backslash, NUL or a %-escape
  kOutsideRoot,  ///< the file's real path is outside the root's (a symbolic link out of it)
  kTooLarge,     ///< above the size limit
};

/// Stable names, used as the `reason` label of embody_http_refused_total.
std::string_view to_string(StaticFileStatus status);

class StaticFiles {
 public:
  /// `root` may be empty (no static files). Its real path is taken now; a root that does not
  /// exist serves nothing.
  explicit StaticFiles(std::string root);
  bool enabled() const { return !root_.empty(); }
  /// `target` is the request path without the query. `/` and directories serve index.html.
  /// Every status but kOk is answered 404. Files above max_bytes are refused.
  StaticFileStatus load(std::string_view target, StaticFile& out,
                        std::size_t max_bytes = 32u << 20) const;

 private:
  std::string root_;
  std::filesystem::path real_root_;  // empty when the root does not exist
};

std::string_view mime_type(std::string_view path);

}  // namespace embody::server
