#pragma once
#include <string>
#include <vector>

namespace rainflood::core {

/// The release version, e.g. "0.1.0".
const char* version();
/// The git commit the build was configured from ("-dirty" when it had local changes).
const char* git_commit();
/// The backends compiled into this build, e.g. {"cpu-openmp", "cuda"}.
std::vector<std::string> compiled_backends();
/// "rainflood 0.1.0 (commit abc123)": the provenance stem written into every product.
std::string version_line();

}  // namespace rainflood::core
