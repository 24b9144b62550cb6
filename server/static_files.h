// Static files: the dashboard under a web root, served by GET/HEAD with the right
// content type and caching. A request path is percent-decoded and must be valid
// UTF-8 (so overlong forms such as %c0%ae are refused) and stay inside the root:
// "..", backslashes, NUL bytes and absolute tricks are refused (400), a
// missing file is 404. "/" is index.html. HTML pages carry a Content-Security-Policy
// that allows only same-origin scripts, styles and connections (WebSocket included).
#pragma once

#include <string>

#include "server/http_reply.h"

namespace flexlab {

/// The file for URL path `path` (no query) under `web_root`.
HttpReply serve_static(const std::string& web_root, const std::string& path);

/// Content type for a file name by extension ("application/octet-stream" if unknown).
std::string content_type_of(const std::string& file);

/// Percent-decoding of a URL component; false on a malformed escape or a NUL byte.
bool url_decode(const std::string& in, std::string& out);

}  // namespace flexlab
