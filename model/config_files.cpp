#include "model/config_files.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <vector>

namespace flexlab {

namespace fs = std::filesystem;

namespace {

bool plain_name(std::string_view n) {
  if (n.empty() || n.size() > 64) return false;
  for (const char c : n) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

// What a client sent, as an error message may show it: printable ASCII, at most 64.
std::string shown(std::string_view s) {
  std::string out;
  for (const char c : s.substr(0, 64)) out += (c >= 0x20 && c < 0x7f) ? c : '?';
  return s.size() > 64 ? out + "…" : out;
}

}  // namespace

bool file_name_safe(std::string_view n) {
  if (n.empty() || n.size() > 64 || n.front() == '.') return false;
  for (const char c : n) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
                    c == '-' || c == '+' || c == '.';
    if (!ok) return false;
  }
  return true;
}

std::string config_file(const std::string& config_dir, std::string_view folder, std::string_view name,
                        const std::string& field) {
  if (!plain_name(name)) {
    throw std::invalid_argument(field + ": expected a name of 1 … 64 letters, digits, '_' or '-', got \"" +
                                shown(name) + "\"");
  }
  const std::string ref = std::string(folder) + "/" + std::string(name) + ".json";
  std::error_code ec;
  const fs::path dir = fs::weakly_canonical(fs::path(config_dir) / folder, ec);
  const fs::path file = ec ? fs::path() : fs::weakly_canonical(dir / (std::string(name) + ".json"), ec);
  const std::string d = dir.string(), f = file.string();
  const bool inside = !ec && f.size() > d.size() && f.compare(0, d.size(), d) == 0 && f[d.size()] == '/';
  if (!inside || !fs::is_regular_file(file, ec)) throw ConfigNotFound(field + ": no " + ref);
  return f;
}

std::string config_reference(const std::string& config_dir, std::string_view folder, std::string_view ref,
                             const std::string& field) {
  const std::string prefix = std::string(folder) + "/";
  constexpr std::string_view ext = ".json";
  if (ref.size() <= prefix.size() + ext.size() || ref.substr(0, prefix.size()) != prefix ||
      ref.substr(ref.size() - ext.size()) != ext) {
    throw std::invalid_argument(field + ": expected \"" + prefix + "<name>.json\", got \"" + shown(ref) + "\"");
  }
  return config_file(config_dir, folder, ref.substr(prefix.size(), ref.size() - prefix.size() - ext.size()), field);
}

namespace {

nlohmann::json parse_config(const std::string& file, const std::string& shown_as, const std::string& field) {
  std::ifstream in(file);
  if (!in) throw std::invalid_argument(field + ": cannot read " + shown_as);
  try {
    return nlohmann::json::parse(in, nullptr, true, /*ignore_comments=*/true);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::invalid_argument(field + ": " + shown_as + ": invalid JSON: " + e.what());
  }
}

}  // namespace

nlohmann::json load_config(const std::string& file, const std::string& shown_as, const std::string& field) {
  nlohmann::json c = parse_config(file, shown_as, field);
  // "extends": a sibling config of the same folder, patched by this one (JSON merge
  // patch), at most kMaxDepth deep and never in a circle.
  constexpr int kMaxDepth = 4;
  const fs::path folder = fs::path(file).parent_path();
  std::vector<std::string> chain = {fs::path(file).stem().string()};
  std::vector<nlohmann::json> patches;
  std::string shown_now = shown_as;
  while (c.is_object() && c.contains("extends")) {
    const std::string where = field + " (" + shown_now + ").extends";
    if (!c["extends"].is_string()) throw std::invalid_argument(where + ": expected the name of a config in its folder");
    const std::string base = c["extends"].get<std::string>();
    if (std::find(chain.begin(), chain.end(), base) != chain.end()) {
      throw std::invalid_argument(where + ": \"" + shown(base) + "\" extends itself (a circle)");
    }
    if (static_cast<int>(chain.size()) > kMaxDepth) {
      throw std::invalid_argument(where + ": more than " + std::to_string(kMaxDepth) + " configs deep");
    }
    const std::string base_file =
        config_file(folder.parent_path().string(), folder.filename().string(), base, where);
    c.erase("extends");
    patches.push_back(std::move(c));
    chain.push_back(base);
    shown_now = folder.filename().string() + "/" + base + ".json";
    c = parse_config(base_file, shown_now, field);
  }
  for (auto it = patches.rbegin(); it != patches.rend(); ++it) c.merge_patch(*it);
  return c;
}

}  // namespace flexlab
