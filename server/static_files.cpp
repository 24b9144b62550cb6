#include "server/static_files.h"

#include <filesystem>
#include <fstream>
#include <sstream>

namespace flexlab {

bool url_decode(const std::string& in, std::string& out) {
  out.clear();
  for (std::size_t i = 0; i < in.size(); ++i) {
    char c = in[i];
    if (c == '%') {
      if (i + 2 >= in.size() || !std::isxdigit(static_cast<unsigned char>(in[i + 1])) ||
          !std::isxdigit(static_cast<unsigned char>(in[i + 2]))) {
        return false;
      }
      c = static_cast<char>(std::stoi(in.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else if (c == '+') {
      c = ' ';
    }
    if (c == '\0') return false;
    out.push_back(c);
  }
  return true;
}

std::string content_type_of(const std::string& file) {
  const std::string ext = std::filesystem::path(file).extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".json" || ext == ".map") return "application/json";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".png") return "image/png";
  if (ext == ".ico") return "image/x-icon";
  if (ext == ".wasm") return "application/wasm";
  if (ext == ".txt" || ext == ".md") return "text/plain; charset=utf-8";
  return "application/octet-stream";
}

HttpReply serve_static(const std::string& web_root, const std::string& path) {
  std::string p;
  if (!url_decode(path, p) || p.empty() || p[0] != '/') {
    return error_reply(400, "bad path", "path", "the URL path is malformed");
  }
  if (!valid_utf8(p)) return error_reply(400, "bad path", "path", "the URL path is not valid UTF-8");
  if (p.find('\\') != std::string::npos) return error_reply(400, "bad path", "path", "backslashes are not allowed");
  std::stringstream ss(p);
  std::string part;
  while (std::getline(ss, part, '/')) {
    if (part == "..") return error_reply(400, "bad path", "path", "\"..\" is not allowed in a path");
  }
  if (p.back() == '/') p += "index.html";
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path root = fs::weakly_canonical(web_root, ec);
  const fs::path file = fs::weakly_canonical(root / p.substr(1), ec);
  // Stay inside the root even through symbolic links.
  const std::string rs = root.string(), fs_ = file.string();
  if (ec || fs_.compare(0, rs.size(), rs) != 0 || (fs_.size() > rs.size() && fs_[rs.size()] != '/')) {
    return error_reply(400, "bad path", "path", "outside the web root");
  }
  if (!fs::is_regular_file(file, ec)) return error_reply(404, "not found", "path", p.substr(0, 200));
  std::ifstream in(file, std::ios::binary);
  std::ostringstream body;
  body << in.rdbuf();
  HttpReply r;
  r.content_type = content_type_of(file.string());
  r.body = body.str();
  const bool html = r.content_type.rfind("text/html", 0) == 0;
  r.headers.push_back({"Cache-Control", html ? "no-cache" : "max-age=3600"});
  r.headers.push_back({"X-Content-Type-Options", "nosniff"});
  if (html) {
    r.headers.push_back({"Content-Security-Policy",
                         "default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; "
                         "connect-src 'self'; img-src 'self' data:; frame-ancestors 'none'"});
  }
  return r;
}

}  // namespace flexlab
