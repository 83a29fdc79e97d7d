// Comparisons of renders shared by the C++ tests: bit-for-bit equality of the image and every pass.
#pragma once

#include "celbound/render.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <vector>

namespace celbound::test {

template <class T, class A>
bool same_bits(const std::vector<T, A>& a, const std::vector<T, A>& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// The image and the passes depth, normal, band, outline and object are the same bits.
inline void expect_same_pixels(const RenderResult& a, const RenderResult& b) {
    EXPECT_TRUE(same_bits(a.image, b.image)) << "image differs";
    EXPECT_TRUE(same_bits(a.depth, b.depth)) << "depth differs";
    EXPECT_TRUE(same_bits(a.normal, b.normal)) << "normal differs";
    EXPECT_TRUE(same_bits(a.band, b.band)) << "band differs";
    EXPECT_TRUE(same_bits(a.outline, b.outline)) << "outline differs";
    EXPECT_TRUE(same_bits(a.object, b.object)) << "object differs";
}

}  // namespace celbound::test
