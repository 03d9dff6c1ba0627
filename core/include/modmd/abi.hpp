#pragma once
// The core ABI version. A plugin records the value it was compiled against (see plugin.hpp);
// the loader refuses a plugin whose value differs. Bump it whenever a public header changes
// in a way that alters class layout, virtual tables or the manifest.
#define MODMD_ABI_VERSION 6

#define MODMD_EXPORT __attribute__((visibility("default")))

namespace modmd {
inline constexpr int abi_version = MODMD_ABI_VERSION;
const char* version_string();  // the modmd release, e.g. "0.1.0"
}  // namespace modmd
