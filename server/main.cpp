// flexlab: command-line entry point (see server/cli.h).
#include "server/cli.h"

int main(int argc, char** argv) { return flexlab::run_cli(argc, argv); }
