// SPDX-License-Identifier: Apache-2.0
// main() of ssdo_hardcases: gtest, plus a child mode (`--hard-child-read FILE MAXPIX`) in
// which the binary only reads one file and prints the outcome, so that a read can be run
// in a fresh process under a lowered address-space limit and its peak memory measured.
#include "hard_util.h"

#include <gtest/gtest.h>

#include <cstring>

int main(int argc, char** argv)
{
    if (argc >= 2 && std::strcmp(argv[1], "--hard-child-read") == 0)
        return hard::child_read_main(argc, argv);
    ::testing::InitGoogleTest(&argc, argv);
    return RUN_ALL_TESTS();
}
