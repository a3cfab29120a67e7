// `skein keys`: the DDS Security credentials of a swarm (keys.cpp, docs/security.md).
#pragma once

#include <string>

namespace skein::cli {

/// Makes the key folder dir for scenario's processes, valid for days. A folder that is not
/// empty is refused unless force, and cleared only when it holds skein keys (ca-private/).
/// On failure nothing is left. Returns 0, 2 (bad input) or 3 (openssl failed).
int make_keys(const std::string& dir, const std::string& scenario, int days, bool force);

/// Checks every identity's credentials in dir for scenario (security.hpp), printing each
/// problem. Returns 0 or 2.
int check_keys(const std::string& dir, const std::string& scenario, bool quiet);

}  // namespace skein::cli
