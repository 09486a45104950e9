// SPDX-License-Identifier: Apache-2.0
#include "core/huge_pages.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

namespace ssdo {
namespace {

// The hint changes where the values live, never what they are: the helpers give what
// assign and a copy give, at sizes below, at and well above a 2 MiB page.
TEST(HugePages, AssignAndCopyHoldTheValues)
{
    for (std::size_t n : {std::size_t(0), std::size_t(1), std::size_t(1) << 19, (std::size_t(3) << 20) + 7}) {
        std::vector<float> v = {5.0f, 6.0f};  // replaced, whatever it held
        detail::assign_huge(v, n, 0.25f);
        ASSERT_EQ(v.size(), n);
        for (float x : v)
            ASSERT_EQ(x, 0.25f);
        for (std::size_t i = 0; i < n; ++i)
            v[i] = float(i % 1000);
        const std::vector<float> c = detail::copy_huge(v);
        EXPECT_EQ(c, v) << n;
    }
    std::vector<std::uint8_t> m;
    detail::assign_huge(m, 4096, std::uint8_t(1));
    EXPECT_EQ(m, std::vector<std::uint8_t>(4096, 1));
}

TEST(HugePages, AdviceOnAnyRangeIsHarmless)
{
    // Ranges smaller than a page, unaligned, and empty: nothing to advise, nothing breaks.
    std::vector<char> b(100, 'x');
    detail::advise_huge_pages(b.data() + 3, 50);
    detail::advise_huge_pages(b.data(), 0);
    detail::advise_huge_pages(nullptr, 0);
    EXPECT_EQ(b, std::vector<char>(100, 'x'));
}

}  // namespace
}  // namespace ssdo
