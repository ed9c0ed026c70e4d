// Child processes of the command line, started without a shell: the arguments go to the
// program as they are, so a results folder named `a'b; rm -rf x` is a folder name and nothing
// else (a command line built for `std::system` or `popen` would run it).
#pragma once

#include <string>
#include <vector>

namespace couav::cli {

struct ProcessResult {
  int exit_code = -1;  // the program's exit status; -1 if it did not start or was killed
  std::string out;     // its standard output, when captured
};

/// Runs `argv` (argv[0] an absolute path) and waits for it. `capture`: its standard output is
/// returned instead of shown; `quiet`: its standard error goes to /dev/null.
ProcessResult run_process(const std::vector<std::string>& argv, bool capture, bool quiet);

}  // namespace couav::cli
