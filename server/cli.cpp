#include "server/cli.h"

#include <iostream>

namespace flexlab {
int run_cli(int, char**) {
  std::cerr << "flexlab: not built yet\n";
  return 2;
}
}  // namespace flexlab
