// Camera parameters and matrices that Celbound refuses, with a message naming what is wrong: bad lens,
// sensor, clip range, shift, scale or transform, singular matrices and reverse-Z projections.
#include "celbound/camera.hpp"
#include "celbound/errors.hpp"

#include "test_support.hpp"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <string>

namespace celbound {
namespace {

TEST(CameraValidation, RejectsBadParameters) {
    EXPECT_NO_THROW(validated(Camera{}));
    auto rejects = [](auto change) {
        Camera c;
        change(c);
        EXPECT_THROW(validated(c), InvalidArgument);
    };
    rejects([](Camera& c) { c.lens = 0.0f; });
    rejects([](Camera& c) { c.lens = -50.0f; });
    rejects([](Camera& c) { c.lens = kNaN; });
    rejects([](Camera& c) { c.lens = kInfinity; });
    rejects([](Camera& c) { c.sensor_width = 0.0f; });
    rejects([](Camera& c) { c.sensor_height = kNaN; });
    rejects([](Camera& c) { c.clip_end = c.clip_start; });
    rejects([](Camera& c) { c.clip_end = 0.01f; });
    rejects([](Camera& c) { c.clip_start = kNaN; });
    rejects([](Camera& c) { c.clip_start = -1.0f; });
    rejects([](Camera& c) { c.clip_start = 0.0f; });  // perspective needs a positive start
    rejects([](Camera& c) { c.shift_x = kNaN; });
    rejects([](Camera& c) { c.ortho_scale = 0.0f; });
    rejects([](Camera& c) { c.pixel_aspect = 0.0f; });
    rejects([](Camera& c) { c.camera_to_world[3][1] = kNaN; });
    rejects([](Camera& c) { c.camera_to_world = test::scale(vec3(1, 0, 1)); });
    rejects([](Camera& c) {
        c.type = ProjectionType::Matrices;
        c.projection = mat4(0.0f);
    });
    rejects([](Camera& c) {
        c.type = ProjectionType::Matrices;
        c.view[0][0] = kInfinity;
    });
    Camera ortho;
    ortho.type = ProjectionType::Orthographic;
    ortho.clip_start = 0.0f;
    EXPECT_NO_THROW(validated(ortho));
}

// Reverse-Z projections (near plane at clip z = +1) would trace from the far plane towards the eye, or,
// with the far plane at infinity, from infinity: refused with a message that names the convention. OpenGL's
// own, perspective (finite and infinite far plane) and orthographic, are taken, from any view.
TEST(CameraValidation, ReverseDepthProjectionsAreRefused) {
    const mat4 view = glm::lookAt(vec3(3, -5, 2), vec3(0, 0, 0.5f), vec3(0, 0, 1));
    const mat4 flip_z = test::scale(vec3(1, 1, -1));
    const mat4 perspective = glm::perspective(0.8f, 1.5f, 0.1f, 100.0f);
    const mat4 infinite = glm::infinitePerspective(0.8f, 1.5f, 0.1f);
    auto camera = [&](const mat4& projection) {
        Camera c;
        c.type = ProjectionType::Matrices;
        c.view = view;
        c.projection = projection;
        return c;
    };
    EXPECT_NO_THROW(validated(camera(perspective)));
    EXPECT_NO_THROW(validated(camera(infinite)));
    EXPECT_NO_THROW(validated(camera(glm::ortho(-2.0f, 2.0f, -1.5f, 1.5f, 0.1f, 100.0f))));
    EXPECT_NO_THROW(validated(camera(glm::ortho(-2.0f, 2.0f, -1.5f, 1.5f, -10.0f, 100.0f))));
    mat4 reverse_infinite(0.0f);  // near -> +1, infinity -> -1
    reverse_infinite[0][0] = infinite[0][0];
    reverse_infinite[1][1] = infinite[1][1];
    reverse_infinite[2][2] = 1.0f;
    reverse_infinite[3][2] = 0.2f;
    reverse_infinite[2][3] = -1.0f;
    for (const mat4& reverse : {flip_z * perspective, reverse_infinite}) {
        try {
            validated(camera(reverse));
            ADD_FAILURE() << "a reverse-Z projection was taken";
        } catch (const InvalidArgument& e) {
            EXPECT_NE(std::string(e.what()).find("reverse-Z"), std::string::npos) << e.what();
        }
    }
}

}  // namespace
}  // namespace celbound
