// What the binary was built from, for the results it writes (versions.txt of an experiment).
#pragma once

namespace couav::cli {
/// The source tree's commit at build time (short hash; "+changes" if tracked files differed
/// from it; "unknown" outside a git checkout). Defined in a file generated at every build.
const char* git_commit();
}  // namespace couav::cli
