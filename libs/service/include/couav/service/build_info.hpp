// What the binary was built from: for the results `couav experiment` writes (versions.txt) and
// for a run's provenance (fleet_sim's start event, docs/SERVICES.md "Provenance").
#pragma once

namespace couav::service {
/// couav's version (CHANGELOG.md).
inline constexpr const char* kVersion = "0.1.0";
/// The source tree's commit at build time (short hash; "+changes" if tracked files differed
/// from it; "unknown" outside a git checkout). Defined in a file generated at every build.
const char* git_commit();
}  // namespace couav::service
