// build/vild: the command-line program (see `vild --help`)
#include "tools/cli/cli.h"

int main(int argc, char** argv) { return vild::cli::run(argc, argv); }
