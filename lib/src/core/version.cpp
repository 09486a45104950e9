// SPDX-License-Identifier: Apache-2.0
#include <ssdo/version.h>

namespace ssdo {
const char* version() { return SSDO_VERSION_STRING; }
}  // namespace ssdo
