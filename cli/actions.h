// SPDX-License-Identifier: Apache-2.0
#pragma once
// The CLI's actions: thin layers over libssdo calls. Each returns an exit code and
// prints errors as "ssdo: error: <file>: <what>".

#include "options.h"

namespace ssdo_cli {

int run_estimate(const Options& opt);
int run_scene(const Options& opt);
int run_inspect(const Options& opt);

}  // namespace ssdo_cli
