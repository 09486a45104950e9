// SPDX-License-Identifier: Apache-2.0
// The option table (options.h): one row per key and per CLI name, every field filled, and
// the defaults those of Settings{} and RunOptions{}.

#include <ssdo/options.h>
#include <ssdo/pipeline.h>

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace {

TEST(OptionTable, KeysAndCliNamesAreUniqueAndFilled)
{
    std::set<std::string> keys, names;
    for (const ssdo::OptionInfo& o : ssdo::option_table()) {
        EXPECT_TRUE(keys.insert(o.key).second) << o.key;
        EXPECT_TRUE(names.insert(o.cli).second) << o.cli;
        EXPECT_EQ(std::string(o.cli).rfind("-", 0), 0u) << o.key;
        EXPECT_FALSE(std::string(o.help).empty()) << o.key;
        EXPECT_FALSE(std::string(o.example).empty()) << o.key;
        EXPECT_EQ(ssdo::find_option(o.key), &o);
    }
    EXPECT_EQ(ssdo::find_option("no_such_option"), nullptr);
}

TEST(OptionTable, DefaultsAreTheStructs)
{
    const ssdo::Settings s;
    const ssdo::RunOptions r;
    EXPECT_EQ(ssdo::find_option("radius")->value, "1");
    EXPECT_EQ(ssdo::find_option("samples")->value, std::to_string(s.samples));
    EXPECT_EQ(ssdo::find_option("interleave")->value, std::to_string(s.interleave));
    EXPECT_EQ(ssdo::find_option("line")->value, std::to_string(s.line_steps));
    EXPECT_EQ(ssdo::find_option("effects")->value, ssdo::format_effects(s.effects));
    EXPECT_EQ(ssdo::find_option("peel")->value, r.peel);
    EXPECT_EQ(ssdo::find_option("working_space")->value, r.working_space);
    EXPECT_EQ(ssdo::find_option("reference_samples")->value, std::to_string(r.reference_samples));
}

}  // namespace
