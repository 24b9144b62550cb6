#include "model/data_dirs.h"

#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace flexlab {

namespace fs = std::filesystem;

std::string installed_data_dir(std::string_view kind) {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return "";
  const fs::path dir = exe.parent_path().parent_path() / "share" / "flexlab" / kind;
  return fs::is_directory(dir, ec) ? dir.string() : "";
}

namespace {

std::string data_dir(const char* env, std::string_view kind, const char* source_tree) {
  if (const char* e = std::getenv(env); e && *e) return e;
  if (std::string d = installed_data_dir(kind); !d.empty()) return d;
  return source_tree;
}

}  // namespace

std::string default_config_dir() {
  return data_dir("FLEXLAB_CONFIG_DIR", "config", FLEXLAB_SOURCE_TREE "/config");
}

std::string default_web_dir() { return data_dir("FLEXLAB_WEB_DIR", "web", FLEXLAB_SOURCE_TREE "/web"); }

}  // namespace flexlab
