// Where FlexLab's data folders are found when no option names them: config/ (mechanisms,
// robots, experiments, labs) and web/ (the dashboard). In order:
//   1. the environment: $FLEXLAB_CONFIG_DIR, $FLEXLAB_WEB_DIR;
//   2. installed beside the executable: <prefix>/share/flexlab/<kind> for an executable in
//      <prefix>/bin (cmake --install, the .deb: /usr/share/flexlab/…);
//   3. the source tree the program was built from (a build tree's binaries).
// A command-line option (--config-dir, --web) wins over all three; the callers check it.
#pragma once

#include <string>
#include <string_view>

namespace flexlab {

/// <exe dir>/../share/flexlab/<kind> when that folder exists, else "" (kind: "config", "web").
std::string installed_data_dir(std::string_view kind);

/// The config folder by the order above.
std::string default_config_dir();

/// The dashboard's folder by the order above.
std::string default_web_dir();

}  // namespace flexlab
