// The offscreen backends: OSMesa clears, draws and reads back exactly at every size it allows,
// refuses sizes past the limit, and keeps two contexts apart; the null backend needs no driver.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <vector>

#include "compositor/backend/gl_program.hpp"
#include "compositor/backend/null_context.hpp"
#include "compositor/backend/offscreen_context.hpp"

namespace {

using namespace m4f::compositor;
using m4f::systems::Errc;
using Rgba = std::array<std::uint8_t, 4>;

std::unique_ptr<OffscreenContext> osmesa(std::uint32_t width, std::uint32_t height) {
  auto context = create_offscreen_context({Backend::OsMesa, width, height});
  if (!context) ADD_FAILURE() << context.error().describe();
  return context ? std::move(*context) : nullptr;
}

Rgba pixel(std::span<const std::uint8_t> rgba, std::uint32_t width, std::uint32_t x, std::uint32_t y) {
  const std::size_t at = (std::size_t{y} * width + x) * 4;
  return {rgba[at], rgba[at + 1], rgba[at + 2], rgba[at + 3]};
}

// Counts the pixels that are not `expected`.
std::size_t mismatches(std::span<const std::uint8_t> rgba, Rgba expected) {
  std::size_t wrong = 0;
  for (std::size_t i = 0; i < rgba.size(); i += 4)
    wrong += rgba[i] != expected[0] || rgba[i + 1] != expected[1] || rgba[i + 2] != expected[2] || rgba[i + 3] != expected[3];
  return wrong;
}

void clear(const GlApi& gl, Rgba colour) {
  gl.ClearColor(colour[0] / 255.0f, colour[1] / 255.0f, colour[2] / 255.0f, colour[3] / 255.0f);
  gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
}

TEST(OsMesaContext, IsACoreProfileOfAtLeast33) {
  auto context = osmesa(16, 16);
  ASSERT_TRUE(context);
  const GlApi& gl = *context->gl();
  GLint major = 0, minor = 0, profile = 0;
  gl.GetIntegerv(GL_MAJOR_VERSION, &major);
  gl.GetIntegerv(GL_MINOR_VERSION, &minor);
  gl.GetIntegerv(GL_CONTEXT_PROFILE_MASK, &profile);
  EXPECT_GE(major * 10 + minor, 33);
  EXPECT_TRUE(profile & GL_CONTEXT_CORE_PROFILE_BIT);
  EXPECT_FALSE(context->info().vendor.empty());
  EXPECT_FALSE(context->info().renderer.empty());
  EXPECT_NE(context->info().version.find("Core Profile"), std::string::npos) << context->info().version;
  std::printf("GL: %s | %s | %s | GLSL %s\n", context->info().vendor.c_str(), context->info().renderer.c_str(),
              context->info().version.c_str(), context->info().shading_language.c_str());
}

TEST(OsMesaContext, ClearsToAColourAndReadsItBackExactly) {
  auto context = osmesa(64, 48);
  ASSERT_TRUE(context);
  clear(*context->gl(), {51, 102, 153, 204});
  auto rgba = context->read_rgba();
  ASSERT_TRUE(rgba) << rgba.error().describe();
  ASSERT_EQ(rgba->size(), 64u * 48 * 4);
  EXPECT_EQ(mismatches(*rgba, {51, 102, 153, 204}), 0u);
}

TEST(OsMesaContext, DrawsATriangleWithACoreProfileShader) {
  constexpr std::uint32_t kWidth = 64, kHeight = 64;
  auto context = osmesa(kWidth, kHeight);
  ASSERT_TRUE(context);
  const GlApi& gl = *context->gl();
  auto program = link_program(gl,
                              "#version 330 core\n"
                              "layout(location = 0) in vec2 position;\n"
                              "void main() { gl_Position = vec4(position, 0.0, 1.0); }\n",
                              "#version 330 core\n"
                              "uniform vec4 colour;\n"
                              "out vec4 fragment;\n"
                              "void main() { fragment = colour; }\n");
  ASSERT_TRUE(program) << program.error().describe();
  // In the upper half of the picture (NDC y up), so the read-back's row order shows too.
  const float triangle[] = {-0.5f, 0.1f, 0.5f, 0.1f, 0.0f, 0.9f};
  GLuint array = 0, buffer = 0;
  gl.GenVertexArrays(1, &array);
  gl.BindVertexArray(array);
  gl.GenBuffers(1, &buffer);
  gl.BindBuffer(GL_ARRAY_BUFFER, buffer);
  gl.BufferData(GL_ARRAY_BUFFER, sizeof triangle, triangle, GL_STATIC_DRAW);
  gl.VertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, nullptr);
  gl.EnableVertexAttribArray(0);
  clear(gl, {0, 0, 64, 255});
  gl.UseProgram(*program);
  gl.Uniform4f(gl.GetUniformLocation(*program, "colour"), 1.0f, 0.5f, 0.0f, 1.0f);
  gl.DrawArrays(GL_TRIANGLES, 0, 3);
  EXPECT_EQ(gl.GetError(), GLenum(GL_NO_ERROR));
  auto rgba = context->read_rgba();
  ASSERT_TRUE(rgba);
  const Rgba inside{255, 128, 0, 255}, outside{0, 0, 64, 255};
  // Row 16 from the top is NDC y 0.48, where the triangle spans x -0.26 to 0.26 (pixels 24-39).
  EXPECT_EQ(pixel(*rgba, kWidth, 32, 16), inside);
  EXPECT_EQ(pixel(*rgba, kWidth, 26, 16), inside);
  EXPECT_EQ(pixel(*rgba, kWidth, 37, 16), inside);
  EXPECT_EQ(pixel(*rgba, kWidth, 8, 16), outside);
  EXPECT_EQ(pixel(*rgba, kWidth, 56, 16), outside);
  EXPECT_EQ(pixel(*rgba, kWidth, 32, 1), outside);   // above the apex
  EXPECT_EQ(pixel(*rgba, kWidth, 32, 48), outside);  // the lower half is empty
  const std::size_t covered = kWidth * kHeight - mismatches(*rgba, inside);
  // Area 1.0 * 0.8 / 2 of the 4 NDC units: 10 % of the pixels.
  EXPECT_NEAR(double(covered) / (kWidth * kHeight), 0.10, 0.005);
  gl.DeleteBuffers(1, &buffer);
  gl.DeleteVertexArrays(1, &array);
  gl.DeleteProgram(*program);
}

TEST(OsMesaContext, ABadShaderIsAnErrorWithTheDriversLog) {
  auto context = osmesa(4, 4);
  ASSERT_TRUE(context);
  auto program = link_program(*context->gl(), "#version 330 core\nvoid main() { gl_Position = nonsense; }\n",
                              "#version 330 core\nout vec4 f;\nvoid main() { f = vec4(1.0); }\n");
  ASSERT_FALSE(program);
  EXPECT_EQ(program.error().code, Errc::Unsupported);
  EXPECT_NE(program.error().message.find("vertex shader does not compile"), std::string::npos);
  EXPECT_NE(program.error().message.find("nonsense"), std::string::npos) << program.error().message;
}

class OsMesaSize : public testing::TestWithParam<std::pair<std::uint32_t, std::uint32_t>> {};

TEST_P(OsMesaSize, ClearsAndReadsBackTheWholeFrame) {
  const auto [width, height] = GetParam();
  auto context = osmesa(width, height);
  ASSERT_TRUE(context);
  EXPECT_EQ(context->width(), width);
  EXPECT_EQ(context->height(), height);
  clear(*context->gl(), {10, 200, 30, 255});
  auto rgba = context->read_rgba();
  ASSERT_TRUE(rgba);
  ASSERT_EQ(rgba->size(), std::size_t{width} * height * 4);
  EXPECT_EQ(mismatches(*rgba, {10, 200, 30, 255}), 0u);
}

INSTANTIATE_TEST_SUITE_P(Sizes, OsMesaSize,
                         testing::Values(std::pair{1u, 1u}, std::pair{640u, 480u}, std::pair{4096u, 4096u},
                                         std::pair{4096u, 1u}, std::pair{1u, 4096u}),
                         [](const auto& size) { return std::to_string(size.param.first) + "x" + std::to_string(size.param.second); });

TEST(OsMesaContext, RefusesSizesPastTheLimitWithAClearError) {
  for (const auto& [width, height] : {std::pair{4097u, 4097u}, std::pair{4097u, 1u}, std::pair{1u, 4097u}}) {
    auto context = create_offscreen_context({Backend::OsMesa, width, height});
    ASSERT_FALSE(context);
    EXPECT_EQ(context.error().code, Errc::LimitExceeded);
    EXPECT_EQ(context.error().message,
              "offscreen size " + std::to_string(width) + "x" + std::to_string(height) + " is larger than 4096x4096");
  }
  auto empty = create_offscreen_context({Backend::OsMesa, 0, 480});
  ASSERT_FALSE(empty);
  EXPECT_EQ(empty.error().code, Errc::Invalid);
  EXPECT_EQ(empty.error().describe(), "compositor/backend: Invalid: offscreen size 0x480 has a zero side");
}

TEST(OsMesaContext, ResizesAndStaysUsableAfterARefusedSize) {
  auto context = osmesa(1, 1);
  ASSERT_TRUE(context);
  auto too_big = context->resize(4097, 16);
  ASSERT_FALSE(too_big);
  EXPECT_EQ(too_big.error().code, Errc::LimitExceeded);
  EXPECT_EQ(context->width(), 1u);
  ASSERT_TRUE(context->resize(320, 200));
  EXPECT_EQ(context->width(), 320u);
  EXPECT_EQ(context->height(), 200u);
  // resize() sets the viewport: a full-frame clear and a draw cover the new size.
  GLint viewport[4] = {};
  context->gl()->GetIntegerv(GL_VIEWPORT, viewport);
  EXPECT_EQ(viewport[2], 320);
  EXPECT_EQ(viewport[3], 200);
  clear(*context->gl(), {1, 2, 3, 4});
  auto rgba = context->read_rgba();
  ASSERT_TRUE(rgba);
  ASSERT_EQ(rgba->size(), 320u * 200 * 4);
  EXPECT_EQ(mismatches(*rgba, {1, 2, 3, 4}), 0u);
}

TEST(OsMesaContext, TwoContextsInOneProcessKeepTheirOwnFrames) {
  auto first = osmesa(32, 32);
  auto second = osmesa(48, 16);
  ASSERT_TRUE(first && second);
  ASSERT_TRUE(first->make_current());
  clear(*first->gl(), {255, 0, 0, 255});
  ASSERT_TRUE(second->make_current());
  clear(*second->gl(), {0, 0, 255, 255});
  // read_rgba makes its context current before it finishes.
  auto a = first->read_rgba();
  ASSERT_TRUE(a);
  EXPECT_EQ(mismatches(*a, {255, 0, 0, 255}), 0u);
  auto b = second->read_rgba();
  ASSERT_TRUE(b);
  ASSERT_EQ(b->size(), 48u * 16 * 4);
  EXPECT_EQ(mismatches(*b, {0, 0, 255, 255}), 0u);
  ASSERT_TRUE(first->make_current());
  clear(*first->gl(), {0, 255, 0, 255});
  a = first->read_rgba();
  ASSERT_TRUE(a);
  EXPECT_EQ(mismatches(*a, {0, 255, 0, 255}), 0u);
  b = second->read_rgba();
  EXPECT_EQ(mismatches(*b, {0, 0, 255, 255}), 0u);
  // The current one can go first; the other stays usable.
  ASSERT_TRUE(first->make_current());
  first.reset();
  ASSERT_TRUE(second->make_current());
  clear(*second->gl(), {9, 9, 9, 9});
  b = second->read_rgba();
  ASSERT_TRUE(b);
  EXPECT_EQ(mismatches(*b, {9, 9, 9, 9}), 0u);
}

TEST(NullContext, GivesFramesOfItsColourWithoutADriver) {
  auto context = create_null_context(8, 4, {1, 2, 3, 4});
  ASSERT_TRUE(context);
  EXPECT_EQ((*context)->gl(), nullptr);
  EXPECT_EQ((*context)->info().renderer, "null");
  ASSERT_TRUE((*context)->make_current());
  auto rgba = (*context)->read_rgba();
  ASSERT_TRUE(rgba);
  ASSERT_EQ(rgba->size(), 8u * 4 * 4);
  EXPECT_EQ(mismatches(*rgba, {1, 2, 3, 4}), 0u);
  ASSERT_TRUE((*context)->resize(3, 5));
  rgba = (*context)->read_rgba();
  ASSERT_EQ(rgba->size(), 3u * 5 * 4);
  EXPECT_EQ(mismatches(*rgba, {1, 2, 3, 4}), 0u);
  auto too_big = (*context)->resize(4097, 1);
  ASSERT_FALSE(too_big);
  EXPECT_EQ(too_big.error().code, Errc::LimitExceeded);
}

TEST(NullContext, IsABackendOfTheFactory) {
  auto context = create_offscreen_context({Backend::Null, 4096, 4096});
  ASSERT_TRUE(context);
  EXPECT_EQ((*context)->width(), 4096u);
  auto rgba = (*context)->read_rgba();
  ASSERT_TRUE(rgba);
  EXPECT_EQ(pixel(*rgba, 4096, 4095, 4095), (Rgba{0, 0, 0, 255}));
  EXPECT_FALSE(create_offscreen_context({Backend::Null, 4097, 4096}));
}

}  // namespace
