// The inverted hull's shell: welded by position, pushed out so that faces move by the width.
#include "lines/hull.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace celbound {
namespace {

TEST(HullShell, SplitCubeStaysClosedAndFacesMoveByTheWidth) {
    // A cube of 24 vertices (split along every edge, as exporters write hard edges).
    const vec3 c[8] = {{-1, -1, -1}, {1, -1, -1}, {-1, 1, -1}, {1, 1, -1}, {-1, -1, 1}, {1, -1, 1}, {-1, 1, 1}, {1, 1, 1}};
    const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    std::vector<vec3> positions;
    std::vector<uvec3> triangles;
    for (const auto& q : quads) {
        const auto base = static_cast<std::uint32_t>(positions.size());
        for (int k = 0; k < 4; ++k) positions.push_back(c[q[k]]);
        triangles.push_back(uvec3(base, base + 1, base + 2));
        triangles.push_back(uvec3(base, base + 2, base + 3));
    }
    const std::vector<std::uint32_t> materials(triangles.size(), 3);
    const MeshData shell = hull_shell(positions, triangles, materials, [](const vec3&, std::uint32_t) { return 0.1f; });
    ASSERT_EQ(shell.positions.size(), 8u);  // welded: one vertex per corner
    for (const vec3& p : shell.positions)
        for (int a = 0; a < 3; ++a) EXPECT_NEAR(std::abs(p[a]), 1.1f, 1e-5f);  // every face 0.1 further out
    ASSERT_EQ(shell.triangles.size(), 12u);
    for (std::uint32_t m : shell.material_slots) EXPECT_EQ(m, 3u);
}

}  // namespace
}  // namespace celbound
