// SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file options.h
/// The one table of a run's options (Settings, settings.h, and RunOptions, pipeline.h):
/// key, default, range, unit and help. The CLI's options and --help are generated from
/// it; the Python keywords and the OIIO recipes' settings are its keys (tests hold them
/// to it). Adding an option is adding a row here and its field.

#include <string>
#include <vector>

namespace ssdo {

struct OptionInfo {
    const char* key;      ///< the Python keyword and recipe setting ("blur_radius")
    const char* cli;      ///< the CLI's option ("--blur-radius")
    const char* arg;      ///< the CLI's argument ("PX"; "" = a flag, which turns it on)
    std::string value;    ///< the default, as --help prints it ("" = none)
    const char* range;    ///< the accepted values ("[0, 16]", "y|z"; "" = any)
    const char* unit;     ///< "world units", "pixels", "degrees" ("" = none)
    const char* help;     ///< one line
    bool hosts;           ///< the Python module and OIIO recipes take it too
    const char* example;  ///< a valid value, as a host passes it (for tests)
};

/// Every option, in --help order.
const std::vector<OptionInfo>& option_table();
/// The row of `key`, or null.
const OptionInfo* find_option(const std::string& key);

}  // namespace ssdo
