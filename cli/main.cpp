// SPDX-License-Identifier: Apache-2.0
// ssdo: the command. Parses the option table and hands over to an action.
#include "actions.h"
#include "options.h"

#include <ssdo/ssdo.h>

#include <cstdio>

int main(int argc, char** argv)
{
    ssdo_cli::Options opt;
    std::string error;
    if (!ssdo_cli::parse_options(argc, argv, opt, error)) {
        std::fprintf(stderr, "ssdo: error: %s\n", error.c_str());
        return 2;
    }
    if (opt.help) {
        std::fputs(ssdo_cli::help_text().c_str(), stdout);
        return 0;
    }
    if (opt.version) {
        std::printf("ssdo %s\n", ssdo::version());
        return 0;
    }
    if (opt.command == "scene")
        return ssdo_cli::run_scene(opt);
    if (opt.command == "inspect")
        return ssdo_cli::run_inspect(opt);
    return ssdo_cli::run_estimate(opt);
}
