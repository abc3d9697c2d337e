// BIFS quantisation (bifs/quant; ISO/IEC 14496-1 §9.3.x; bifs.md §5.2, §6, §10.3-§10.5): the
// formulas on hand-computed bit strings, the table bounds, the unit-cube normals and rotations,
// categories 13 and 14, the efficient SFFloat, the QP scope rules and GPAC's missing-bounds rule.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "bifs/quant/quantizer.hpp"
#include "bifs/scene/node.hpp"
#include "bifs/scene/scene_graph.hpp"

namespace m4f::bifs {
namespace {

using systems::BitReader;
using systems::BitWriter;
using systems::Errc;

// Bits written as text, '0'/'1', blanks ignored.
struct Bits {
  std::vector<std::uint8_t> bytes;
  std::uint64_t count = 0;
};
Bits bits(std::string_view text) {
  BitWriter writer;
  for (char c : text)
    if (c == '0' || c == '1') writer.write_bit(c == '1');
  const std::uint64_t count = writer.bit_count();
  return {writer.take(), count};
}
std::string as_text(const BitWriter& writer) {
  std::string text;
  for (std::uint64_t i = 0; i < writer.bit_count(); ++i)
    text += ((writer.bytes()[i / 8] >> (7 - i % 8)) & 1) != 0 ? '1' : '0';
  return text;
}
std::string strip(std::string_view text) {
  std::string out;
  for (char c : text)
    if (c == '0' || c == '1') out += c;
  return out;
}

const FieldSpec& field(std::string_view node_name, std::string_view field_name) {
  const NodeSpec* node_spec = node_by_name(node_name);
  if (node_spec == nullptr) ADD_FAILURE() << "no node " << node_name;
  const FieldSpec* spec = node_spec->field_by_name(field_name);
  if (spec == nullptr) ADD_FAILURE() << node_name << " has no field " << field_name;
  return *spec;
}

QuantField linear_field(QuantCategory category, Bounds bounds = {}) {
  QuantField field;
  field.category = std::uint8_t(category);
  field.bounds = bounds;
  return field;
}

QuantizationParameters position3d(float min, float max, std::int32_t nb_bits) {
  QuantizationParameters qp;
  qp.position3d_quant = true;
  qp.position3d_min = {min, min, min};
  qp.position3d_max = {max, max, max};
  qp.position3d_bits = nb_bits;
  return qp;
}

FieldValue decode_ok(std::string_view text, const QuantField& quant, FieldType type, const QuantizationParameters& qp,
                     const QuantState& state = {}, const QuantOptions& options = {}) {
  const Bits in = bits(text);
  BitReader reader(in.bytes);
  auto value = decode_quantized(reader, quant, type, qp, state, options);
  EXPECT_TRUE(value.ok()) << value.error().describe();
  EXPECT_EQ(reader.position(), in.count) << "bits consumed";
  return value.ok() ? *value : FieldValue{};
}

std::string encode_ok(const QuantField& quant, const FieldValue& value, const QuantizationParameters& qp,
                      const QuantState& state = {}, const QuantOptions& options = {}) {
  BitWriter writer;
  const auto result = encode_quantized(writer, quant, value, qp, state, options);
  EXPECT_TRUE(result.ok()) << result.error().describe();
  return as_text(writer);
}

// ---------------------------------------------------------------------------------------------
// Linear categories (bifs.md §6.3).

TEST(BifsQuantLinear, Position3DOnFourBits) {
  const FieldSpec& translation = field("Transform", "translation");
  ASSERT_EQ(translation.quant_category, 1);
  const QuantizationParameters qp = position3d(0, 10, 4);
  ASSERT_TRUE(is_quantized(translation, qp));
  // q = 0 -> Min, q = 15 -> Max, q = 5 -> 10*5/15.
  const FieldValue value = decode_ok("0000 1111 0101", QuantField::of(translation), FieldType::SFVec3f, qp);
  const Vec3f v = std::get<Vec3f>(value);
  EXPECT_EQ(v.x, 0.0f);
  EXPECT_EQ(v.y, 10.0f);
  EXPECT_EQ(v.z, 10.0f * 5.0f / 15.0f);
  EXPECT_NEAR(v.z, 10.0 / 3.0, 1e-6);
  EXPECT_EQ(encode_ok(QuantField::of(translation), value, qp), strip("0000 1111 0101"));
}

TEST(BifsQuantLinear, FormulaEnds) {
  EXPECT_EQ(inverse_quantize(-1, 3, 8, 0), -1.0f);
  EXPECT_EQ(inverse_quantize(-1, 3, 8, 255), 3.0f);
  EXPECT_EQ(inverse_quantize(-1, 3, 8, 51), -1.0f + 4.0f * 51.0f / 255.0f);
  EXPECT_EQ(inverse_quantize(2, 5, 0, 0), 2.0f);  // 0 bits: always Min
  EXPECT_EQ(quantize(-1, 3, 8, -7), 0u);          // clamped
  EXPECT_EQ(quantize(-1, 3, 8, 9), 255u);
  EXPECT_EQ(quantize(0, 1, 8, 0.5f), 128u);        // 127.5 rounds up
}

TEST(BifsQuantLinear, EveryCodeRoundTrips) {
  for (unsigned nb = 1; nb <= 10; ++nb)
    for (std::uint32_t q = 0; q < (1u << nb); ++q) {
      const float v = inverse_quantize(-3.5f, 12.25f, nb, q);
      EXPECT_EQ(quantize(-3.5f, 12.25f, nb, v), q) << nb << " bits, q " << q;
    }
}

TEST(BifsQuantLinear, BoundsIntersectWithTheTable) {
  // Material.transparency: category 4 (color), table [0,1].
  const FieldSpec& transparency = field("Material", "transparency");
  ASSERT_EQ(transparency.quant_category, 4);
  QuantizationParameters qp;
  qp.color_min = -1;
  qp.color_max = 2;
  auto range = linear_range(QuantField::of(transparency), qp);
  ASSERT_TRUE(range);
  EXPECT_EQ(range->min[0], 0.0f);
  EXPECT_EQ(range->max[0], 1.0f);
  qp.color_min = 0.25f;
  qp.color_max = 0.5f;
  range = linear_range(QuantField::of(transparency), qp);
  EXPECT_EQ(range->min[0], 0.25f);
  EXPECT_EQ(range->max[0], 0.5f);
  EXPECT_EQ(range->bits, 8u);

  // Position: per component, against a scalar table bound.
  QuantizationParameters position;
  position.position3d_quant = true;
  position.position3d_min = {-1, 2, -3};
  position.position3d_max = {4, 9, 1};
  range = linear_range(linear_field(QuantCategory::Position3D, {true, true, 0, 5}), position);
  ASSERT_TRUE(range);
  EXPECT_EQ(range->min, (std::array<float, 3>{0, 2, 0}));
  EXPECT_EQ(range->max, (std::array<float, 3>{4, 5, 1}));
  // Decoding uses the intersection: 2 bits, q = 3 -> Max per component.
  position.position3d_bits = 2;
  const Vec3f v = std::get<Vec3f>(
      decode_ok("11 00 01", linear_field(QuantCategory::Position3D, {true, true, 0, 5}), FieldType::SFVec3f, position));
  EXPECT_EQ(v.x, 4.0f);
  EXPECT_EQ(v.y, 2.0f);
  EXPECT_EQ(v.z, 1.0f / 3.0f);
}

TEST(BifsQuantLinear, ColorAndTwoDimensionalTypes) {
  const FieldSpec& diffuse = field("Material", "diffuseColor");
  QuantizationParameters qp;  // colour on by default: [0,1] on 8 bits
  const Color c = std::get<Color>(decode_ok("00000000 11111111 10000000", QuantField::of(diffuse), FieldType::SFColor, qp));
  EXPECT_EQ(c.r, 0.0f);
  EXPECT_EQ(c.g, 1.0f);
  EXPECT_EQ(c.b, 128.0f / 255.0f);

  QuantizationParameters p2;
  p2.position2d_quant = true;
  p2.position2d_min = {-2, 0};
  p2.position2d_max = {2, 8};
  p2.position2d_bits = 3;
  const Vec2f v = std::get<Vec2f>(decode_ok("000 111", linear_field(QuantCategory::Position2D), FieldType::SFVec2f, p2));
  EXPECT_EQ(v, (Vec2f{-2, 8}));
}

TEST(BifsQuantLinear, Errors) {
  const QuantizationParameters qp = position3d(0, 10, 4);
  const Bits in = bits("0000 0000 0000");
  {  // SFRotation and SFInt32 cannot take a linear category (GPAC: non-compliant).
    BitReader reader(in.bytes);
    EXPECT_EQ(decode_quantized(reader, linear_field(QuantCategory::Position3D), FieldType::SFRotation, qp, {})
                  .error()
                  .code,
              Errc::Invalid);
  }
  {  // Bounds that stay infinite cannot be quantised.
    QuantizationParameters open;
    open.position3d_quant = true;
    BitReader reader(in.bytes);
    EXPECT_EQ(decode_quantized(reader, linear_field(QuantCategory::Position3D), FieldType::SFVec3f, open, {})
                  .error()
                  .code,
              Errc::Invalid);
  }
  {  // nbBits out of 0..31.
    BitReader reader(in.bytes);
    EXPECT_EQ(decode_quantized(reader, linear_field(QuantCategory::Position3D), FieldType::SFVec3f, position3d(0, 1, 40),
                               {})
                  .error()
                  .code,
              Errc::Invalid);
  }
  {  // Truncated.
    const Bits short_in = bits("0000 0000");
    BitReader reader(short_in.bytes);
    EXPECT_EQ(decode_quantized(reader, linear_field(QuantCategory::Position3D), FieldType::SFVec3f, position3d(0, 1, 12),
                               {})
                  .error()
                  .code,
              Errc::Truncated);
  }
  {  // The encoder clamps.
    EXPECT_EQ(encode_ok(linear_field(QuantCategory::Position3D), Vec3f{-5, 50, 5}, qp), strip("0000 1111 1000"));
  }
}

// ---------------------------------------------------------------------------------------------
// Which categories a QP enables (bifs.md §10.3).

TEST(BifsQuantEnable, FlagsPerCategory) {
  QuantizationParameters qp;  // defaults: color, textureCoordinate, angle, key, normal on
  const auto on = [&](QuantCategory category, FieldType type) {
    return is_quantized(linear_field(category), type, qp);
  };
  EXPECT_FALSE(on(QuantCategory::Position3D, FieldType::SFVec3f));
  EXPECT_FALSE(on(QuantCategory::Position2D, FieldType::SFVec2f));
  EXPECT_FALSE(on(QuantCategory::DrawOrder, FieldType::SFFloat));
  EXPECT_TRUE(on(QuantCategory::Color, FieldType::SFColor));
  EXPECT_TRUE(on(QuantCategory::TextureCoordinate, FieldType::SFVec2f));
  EXPECT_TRUE(on(QuantCategory::Angle, FieldType::SFFloat));
  EXPECT_FALSE(on(QuantCategory::Scale, FieldType::SFVec3f));
  EXPECT_TRUE(on(QuantCategory::InterpolatorKeys, FieldType::SFFloat));
  EXPECT_TRUE(on(QuantCategory::Normal, FieldType::SFVec3f));
  EXPECT_TRUE(on(QuantCategory::Rotation, FieldType::SFRotation));
  EXPECT_FALSE(on(QuantCategory::Size3D, FieldType::SFVec3f));
  EXPECT_FALSE(on(QuantCategory::Size2D, FieldType::SFVec2f));
  EXPECT_TRUE(on(QuantCategory::LinearScalar, FieldType::SFInt32));  // always, under a QP
  EXPECT_TRUE(on(QuantCategory::CoordIndex, FieldType::SFInt32));
  EXPECT_TRUE(on(QuantCategory::Reserved, FieldType::SFFloat));
  EXPECT_FALSE(on(QuantCategory::None, FieldType::SFFloat));
  EXPECT_FALSE(on(QuantCategory::Color, FieldType::SFString));  // not a quantisable type
  EXPECT_FALSE(on(QuantCategory::Reserved, FieldType::SFVec4f));  // so GPAC codes Vec4f natively

  qp.color_quant = false;
  qp.normal_quant = false;
  qp.size_quant = true;
  EXPECT_FALSE(on(QuantCategory::Color, FieldType::SFColor));
  EXPECT_FALSE(on(QuantCategory::Normal, FieldType::SFVec3f));
  EXPECT_FALSE(on(QuantCategory::Rotation, FieldType::SFRotation));  // rotations follow normalQuant
  EXPECT_TRUE(on(QuantCategory::Size3D, FieldType::SFFloat));
  EXPECT_TRUE(on(QuantCategory::Size2D, FieldType::SFVec2f));

  // FAP integers are category 0: always 32-bit (bifs.md §10.3).
  EXPECT_FALSE(is_quantized(field("FAP", "open_jaw"), qp));
  EXPECT_TRUE(is_quantized(field("FIT", "FAPs"), qp));
}

TEST(BifsQuantEnable, ReservedCategoryIsUnsupported) {
  const Bits in = bits("0");
  BitReader reader(in.bytes);
  EXPECT_EQ(decode_quantized(reader, linear_field(QuantCategory::Reserved), FieldType::SFFloat, {}, {}).error().code,
            Errc::Unsupported);
}

// ---------------------------------------------------------------------------------------------
// Category 13 (face nodes, bifs.md §10.3) and 14.

TEST(BifsQuantIntegers, FaceNodesCategory13) {
  const QuantizationParameters qp;
  const FieldSpec& faps = field("FIT", "FAPs");  // -1 + read(7)
  ASSERT_EQ(faps.quant_category, 13);
  ASSERT_EQ(faps.quant13_bits, 7);
  EXPECT_EQ(std::get<std::int32_t>(decode_ok("0000000", QuantField::of(faps), FieldType::SFInt32, qp)), -1);
  EXPECT_EQ(std::get<std::int32_t>(decode_ok("1000101", QuantField::of(faps), FieldType::SFInt32, qp)), 68);
  EXPECT_EQ(encode_ok(QuantField::of(faps), std::int32_t{3}, qp), "0000100");

  const FieldSpec& fap_id = field("FaceDefTables", "fapID");  // 1 + read(7)
  ASSERT_EQ(fap_id.quant13_bits, 7);
  EXPECT_EQ(std::get<std::int32_t>(decode_ok("0000000", QuantField::of(fap_id), FieldType::SFInt32, qp)), 1);
  EXPECT_EQ(std::get<std::int32_t>(decode_ok("1000011", QuantField::of(fap_id), FieldType::SFInt32, qp)), 68);

  const FieldSpec& select = field("Viseme", "viseme_select1");  // read(5)
  ASSERT_EQ(select.quant13_bits, 5);
  EXPECT_EQ(std::get<std::int32_t>(decode_ok("01010", QuantField::of(select), FieldType::SFInt32, qp)), 10);
  EXPECT_EQ(encode_ok(QuantField::of(select), std::int32_t{31}, qp), "11111");

  // Out of range for the encoder.
  BitWriter writer;
  EXPECT_EQ(encode_quantized(writer, QuantField::of(faps), std::int32_t{-2}, qp, {}).error().code, Errc::Invalid);
  EXPECT_EQ(encode_quantized(writer, QuantField::of(select), std::int32_t{32}, qp, {}).error().code, Errc::Invalid);
  // Only SFInt32 takes category 13.
  const Bits in = bits("00000");
  BitReader reader(in.bytes);
  EXPECT_EQ(decode_quantized(reader, QuantField::of(select), FieldType::SFFloat, qp, {}).error().code, Errc::Invalid);
}

TEST(BifsQuantIntegers, CoordIndexBits) {
  EXPECT_EQ(coord_index_bits(0), 0u);
  EXPECT_EQ(coord_index_bits(1), 1u);
  EXPECT_EQ(coord_index_bits(2), 2u);
  EXPECT_EQ(coord_index_bits(3), 2u);
  EXPECT_EQ(coord_index_bits(4), 3u);
  EXPECT_EQ(coord_index_bits(7), 3u);
  EXPECT_EQ(coord_index_bits(8), 4u);
  EXPECT_EQ(coord_index_bits(255), 8u);
  EXPECT_EQ(coord_index_bits(256), 9u);
  // GPAC's double formula equals the exact ceil(log2(N+1)) (N+1 a power of two included).
  for (std::uint32_t n = 1; n < (1u << 20); ++n) {
    const auto exact = static_cast<unsigned>(std::bit_width(n));  // ceil(log2(n+1))
    ASSERT_EQ(coord_index_bits(n), exact) << n;
  }
  // Past 2^20 the double rounding of log1p(N)/log(2) shows at N = 2^29-1 and 2^31-1, where
  // GPAC's formula gives one bit more than ceil(log2(N+1)); we keep GPAC's value.
  for (unsigned k = 20; k < 32; ++k) {
    const unsigned gpac_extra = (k == 29 || k == 31) ? 1 : 0;
    EXPECT_EQ(coord_index_bits((1u << k) - 1), k + gpac_extra) << k;
    EXPECT_EQ(coord_index_bits(1u << k), k + 1) << k;
  }
}

TEST(BifsQuantIntegers, CoordIndexUsesThePointCount) {
  const QuantizationParameters qp;
  const FieldSpec& coord_index = field("IndexedFaceSet", "coordIndex");
  ASSERT_EQ(coord_index.quant_category, 14);
  QuantState state;
  state.set_coord_count(4);  // 3 bits; value = -1 + q (GPAC adds the table minimum)
  EXPECT_EQ(std::get<std::int32_t>(decode_ok("000", QuantField::of(coord_index), FieldType::SFInt32, qp, state)), -1);
  EXPECT_EQ(std::get<std::int32_t>(decode_ok("100", QuantField::of(coord_index), FieldType::SFInt32, qp, state)), 3);
  EXPECT_EQ(encode_ok(QuantField::of(coord_index), std::int32_t{2}, qp, state), "011");

  // No Coordinate before the index field: not decodable.
  const Bits in = bits("000");
  BitReader reader(in.bytes);
  EXPECT_EQ(decode_quantized(reader, QuantField::of(coord_index), FieldType::SFInt32, qp, QuantState{}).error().code,
            Errc::Invalid);
}

TEST(BifsQuantIntegers, PointCountLifetimeAsGpac) {
  QuantState state;
  // IndexedFaceSet { coord Coordinate { point [8 items] } coordIndex [...] }, QP active.
  const auto ifs = state.enter_node(false, true);
  const auto coord = state.enter_node(true, true);
  state.on_mf_count(8, true);
  EXPECT_FALSE(state.coord_count());  // only once the Coordinate is done
  state.leave_node(coord, true);
  ASSERT_TRUE(state.coord_count());
  EXPECT_EQ(*state.coord_count(), 8u);
  state.on_mf_count(30, true);  // the coordIndex list itself does not change it
  EXPECT_EQ(*state.coord_count(), 8u);
  state.leave_node(ifs, true);
  EXPECT_FALSE(state.coord_count());  // gone with the geometry node

  // A USE of a Coordinate restores its count.
  const auto ifs2 = state.enter_node(false, true);
  state.on_coordinate_use(5, true);
  EXPECT_EQ(*state.coord_count(), 5u);
  state.leave_node(ifs2, true);
  EXPECT_FALSE(state.coord_count());

  // Without a QP nothing is recorded.
  const auto coord3 = state.enter_node(true, false);
  state.on_mf_count(8, false);
  state.leave_node(coord3, false);
  EXPECT_FALSE(state.coord_count());
}

// ---------------------------------------------------------------------------------------------
// Normals and rotations on the unit cube.

double angle_between(Vec3f a, Vec3f b) {
  const double dot = double(a.x) * b.x + double(a.y) * b.y + double(a.z) * b.z;
  const double la = std::sqrt(double(a.x) * a.x + double(a.y) * a.y + double(a.z) * a.z);
  const double lb = std::sqrt(double(b.x) * b.x + double(b.y) * b.y + double(b.z) * b.z);
  return std::acos(std::clamp(dot / (la * lb), -1.0, 1.0));
}

// The bound: each cube coordinate x is off by at most half a step e = 1/(2(2^(N-1)-1)); the face
// point t = tan(pi/4 x) then by at most pi/2·e per component; projecting onto the sphere
// shrinks distances, so the chord is at most sqrt(k)·pi/2·e for k components.
double sphere_error_bound(unsigned nb_bits, unsigned components) {
  const double e = 0.5 / double((1u << (nb_bits - 1)) - 1);
  return std::sqrt(double(components)) * (std::numbers::pi / 2) * e + 1e-5;
}

TEST(BifsQuantNormal, HandComputedBits) {
  // direction 0, orientation 2, both components at the centre code 2^(N-1): (0, 0, 1).
  const Bits z = bits("0 10 10000000 10000000");
  BitReader reader(z.bytes);
  auto normal = decode_normal(reader, 8);
  ASSERT_TRUE(normal.ok());
  EXPECT_EQ(*normal, (Vec3f{0, 0, 1}));
  EXPECT_EQ(reader.position(), z.count);
  // direction 1, orientation 0: (-1, 0, 0).
  const Bits minus_x = bits("1 00 10000000 10000000");
  BitReader reader2(minus_x.bytes);
  EXPECT_EQ(*decode_normal(reader2, 8), (Vec3f{-1, 0, 0}));
  // 3 bits, orientation 0, first component at the top code 7 (x = +1, t = tan(pi/4) = 1),
  // second at code 0 (c = -4, x = -4/3): n = (1, 1, tan(-pi/3)) normalised.
  const Bits edge = bits("0 00 111 000");
  BitReader reader3(edge.bytes);
  const Vec3f n = *decode_normal(reader3, 3);
  const double t2 = std::tan(std::numbers::pi / 4 * (-4.0 / 3.0));
  const double len = std::sqrt(2 + t2 * t2);
  EXPECT_NEAR(n.x, 1 / len, 1e-6);
  EXPECT_NEAR(n.y, 1 / len, 1e-6);
  EXPECT_NEAR(n.z, t2 / len, 1e-6);
  // Orientation 3 does not exist for normals.
  const Bits bad = bits("0 11 10000000 10000000");
  BitReader reader4(bad.bytes);
  EXPECT_EQ(decode_normal(reader4, 8).error().code, Errc::Invalid);
}

TEST(BifsQuantNormal, EncoderWritesTheFaceAndDirection) {
  BitWriter writer;
  ASSERT_TRUE(encode_normal(writer, 8, Vec3f{0, 0, 1}).ok());
  EXPECT_EQ(as_text(writer), strip("0 10 10000000 10000000"));
  BitWriter writer2;
  ASSERT_TRUE(encode_normal(writer2, 8, Vec3f{0, -3, 0}).ok());  // not unit: normalised first
  EXPECT_EQ(as_text(writer2), strip("1 01 10000000 10000000"));
  BitWriter writer3;
  EXPECT_EQ(encode_normal(writer3, 8, Vec3f{0, 0, 0}).error().code, Errc::Invalid);
  EXPECT_EQ(encode_normal(writer3, 1, Vec3f{0, 0, 1}).error().code, Errc::Invalid);
}

TEST(BifsQuantNormal, RoundTripsAllFacesAndDirections) {
  std::vector<Vec3f> directions = {{1, 0, 0},        {-1, 0, 0},     {0, 1, 0},        {0, -1, 0},
                                   {0, 0, 1},        {0, 0, -1},     {1, 1, 1},        {-1, -1, -1},
                                   {0.3f, -0.9f, 0.2f}, {-0.5f, 0.1f, 0.85f}, {0.7f, 0.7f, -0.1f}, {0.01f, -0.02f, -1}};
  std::mt19937 random(7);
  std::normal_distribution<float> gauss;
  for (int i = 0; i < 300; ++i) directions.push_back({gauss(random), gauss(random), gauss(random)});
  for (unsigned nb : {4u, 8u, 12u, 16u}) {
    const QuantizationParameters qp = [&] {
      QuantizationParameters p;
      p.normal_bits = std::int32_t(nb);
      return p;
    }();
    const QuantField quant = QuantField::of(field("Normal", "vector"));
    ASSERT_EQ(quant.category, 9);
    std::array<bool, 6> faces{};
    for (const Vec3f& d : directions) {
      BitWriter writer;
      ASSERT_TRUE(encode_quantized(writer, quant, d, qp, {}).ok());
      EXPECT_EQ(writer.bit_count(), 3 + 2 * nb);
      const auto bytes = writer.take();
      BitReader reader(bytes);
      const auto value = decode_quantized(reader, quant, FieldType::SFVec3f, qp, {});
      ASSERT_TRUE(value.ok()) << value.error().describe();
      const Vec3f n = std::get<Vec3f>(*value);
      EXPECT_NEAR(std::sqrt(n.x * n.x + n.y * n.y + n.z * n.z), 1.0, 1e-5);
      EXPECT_LE(angle_between(d, n), sphere_error_bound(nb, 2)) << nb << " bits, " << d.x << " " << d.y << " " << d.z;
      BitReader header(bytes);
      const bool negative = header.read_bit();
      faces[header.read(2) * 2 + (negative ? 1 : 0)] = true;
    }
    for (bool face : faces) EXPECT_TRUE(face) << "every face and direction is exercised";
  }
}

// The rotation distance between two rotations, in radians.
double rotation_distance(Rotation a, Rotation b) {
  const auto quat = [](Rotation r) {
    const double len = std::sqrt(double(r.x) * r.x + double(r.y) * r.y + double(r.z) * r.z);
    const double s = len == 0 ? 0 : std::sin(r.angle / 2.0) / len;
    return std::array<double, 4>{std::cos(r.angle / 2.0), r.x * s, r.y * s, r.z * s};
  };
  const auto qa = quat(a), qb = quat(b);
  const double dot = qa[0] * qb[0] + qa[1] * qb[1] + qa[2] * qb[2] + qa[3] * qb[3];
  return 2 * std::acos(std::clamp(std::fabs(dot), 0.0, 1.0));
}

TEST(BifsQuantRotation, IdentityBits) {
  // orientation 0 (w), the three vector components at the centre: the identity, axis 0 0 1.
  const Bits identity = bits("00 10000000 10000000 10000000");
  BitReader reader(identity.bytes);
  const auto rotation = decode_rotation(reader, 8);
  ASSERT_TRUE(rotation.ok());
  EXPECT_EQ(*rotation, (Rotation{0, 0, 1, 0}));
  BitWriter writer;
  ASSERT_TRUE(encode_rotation(writer, 8, Rotation{0, 1, 0, 0}).ok());  // any axis, angle 0
  EXPECT_EQ(as_text(writer), strip("00 10000000 10000000 10000000"));
  // Orientation 3 (z): a half turn about z.
  const Bits half_turn = bits("11 10000000 10000000 10000000");
  BitReader reader2(half_turn.bytes);
  const Rotation r = *decode_rotation(reader2, 8);
  EXPECT_NEAR(r.angle, std::numbers::pi, 1e-6);
  EXPECT_NEAR(r.z, 1, 1e-6);
}

TEST(BifsQuantRotation, RoundTripsAllOrientations) {
  std::vector<Rotation> rotations = {
      {0, 0, 1, 0},       {1, 0, 0, 0.3f},    {0, 1, 0, 1.2f},     {0, 0, 1, 3.0f},    {1, 0, 0, 3.1f},
      {0, 1, 0, 2.9f},    {0, 0, 1, -2.5f},   {1, 1, 1, 2.094f},   {-1, 2, 0.5f, 5.5f}, {0.3f, -0.2f, 0.9f, 6.2f},
      {1, 0, 0, -0.7f},   {0, -1, 0, 4.0f},
  };
  std::mt19937 random(11);
  std::normal_distribution<float> gauss;
  std::uniform_real_distribution<float> angle(-6.3f, 6.3f);
  for (int i = 0; i < 300; ++i) rotations.push_back({gauss(random), gauss(random), gauss(random), angle(random)});
  const QuantField quant = QuantField::of(field("Transform", "rotation"));
  ASSERT_EQ(quant.category, 10);
  for (unsigned nb : {6u, 8u, 12u, 16u}) {
    QuantizationParameters qp;
    qp.normal_bits = std::int32_t(nb);
    std::array<bool, 4> orientations{};
    for (const Rotation& r : rotations) {
      BitWriter writer;
      ASSERT_TRUE(encode_quantized(writer, quant, r, qp, {}).ok());
      EXPECT_EQ(writer.bit_count(), 2 + 3 * nb);
      const auto bytes = writer.take();
      BitReader reader(bytes);
      const auto value = decode_quantized(reader, quant, FieldType::SFRotation, qp, {});
      ASSERT_TRUE(value.ok()) << value.error().describe();
      const Rotation d = std::get<Rotation>(*value);
      // |dq| <= sqrt(3)·pi/2·e, and the rotation distance is about twice the quaternion chord.
      EXPECT_LE(rotation_distance(r, d), 2.01 * sphere_error_bound(nb, 3))
          << nb << " bits, " << r.x << " " << r.y << " " << r.z << " " << r.angle;
      BitReader header(bytes);
      orientations[header.read(2)] = true;
    }
    for (bool o : orientations) EXPECT_TRUE(o) << "every orientation is exercised";
  }
}

TEST(BifsQuantRotation, NeedsTheRightType) {
  const Bits in = bits("00 10000000 10000000 10000000");
  BitReader reader(in.bytes);
  EXPECT_EQ(decode_quantized(reader, linear_field(QuantCategory::Rotation), FieldType::SFVec3f, {}, {}).error().code,
            Errc::Invalid);
  BitReader reader2(in.bytes);
  EXPECT_EQ(decode_quantized(reader2, linear_field(QuantCategory::Normal), FieldType::SFRotation, {}, {}).error().code,
            Errc::Invalid);
}

// ---------------------------------------------------------------------------------------------
// Efficient SFFloat coding (bifs.md §5.2).

std::string efficient_bits(float value) {
  BitWriter writer;
  EXPECT_TRUE(encode_efficient_float(writer, value).ok());
  return as_text(writer);
}
float efficient_round_trip(float value) {
  BitWriter writer;
  EXPECT_TRUE(encode_efficient_float(writer, value).ok());
  const auto count = writer.bit_count();
  const auto bytes = writer.take();
  BitReader reader(bytes);
  const auto decoded = decode_efficient_float(reader);
  EXPECT_TRUE(decoded.ok());
  EXPECT_EQ(reader.position(), count);
  return decoded.ok() ? *decoded : std::numeric_limits<float>::quiet_NaN();
}

TEST(BifsQuantEfficientFloat, HandComputedBits) {
  EXPECT_EQ(efficient_bits(0.0f), "0000");
  EXPECT_EQ(efficient_bits(-0.0f), "0000");
  // 1.0: mantLen 1 (no mantissa bits), expLen 0, sign 0.
  EXPECT_EQ(efficient_bits(1.0f), strip("0001 000 0"));
  // -2.5 = -1.25·2^1: mantissa 0x1000 on 13 bits (mantLen 14), expLen 1, exp sign 0, no exp bits.
  EXPECT_EQ(efficient_bits(-2.5f), strip("1110 001 1 1000000000000 0"));
  // 0.5 = 2^-1: expLen 1, exp sign 1.
  EXPECT_EQ(efficient_bits(0.5f), strip("0001 001 0 1"));
  // 1e-3f = 0x3A83126F: fraction >> 9 = 0x189 (9 bits, mantLen 10); exponent -10 = -1010b:
  // expLen 4, exp sign 1, then 010.
  EXPECT_EQ(efficient_bits(1e-3f), strip("1010 100 0 110001001 1 010"));
  const Bits decoded = bits(strip("0000"));
  BitReader reader(decoded.bytes);
  EXPECT_EQ(*decode_efficient_float(reader), 0.0f);
}

TEST(BifsQuantEfficientFloat, RoundTrips) {
  // Values with at most 14 significant fraction bits come back exactly.
  for (float v : {0.0f, 1.0f, -1.0f, -2.5f, 0.5f, 0.75f, 1024.0f, -3.0f, 6.0f, 1.5f, 0.125f, 96.0f})
    EXPECT_EQ(efficient_round_trip(v), v) << v;
  // Others keep the top 14 fraction bits: relative error < 2^-14 (truncation).
  for (float v : {1e-3f, 3.14159265f, -2.7182818f, 1e30f, -1e-30f, 123456.789f, FLT_MAX, FLT_MIN}) {
    const float back = efficient_round_trip(v);
    EXPECT_LE(std::fabs(double(back) - v), std::fabs(double(v)) * (1.0 / 16384)) << v;
    EXPECT_LE(std::fabs(back), std::fabs(v)) << "truncated towards zero";
  }
  // Denormals keep the same 14 fraction bits: an absolute error below 2^9 denormal steps.
  const float denormal = 1e-40f;
  EXPECT_LE(std::fabs(double(efficient_round_trip(denormal)) - denormal),
            512.0 * std::numeric_limits<float>::denorm_min());
  EXPECT_GT(efficient_round_trip(denormal), 0.0f);
  BitWriter writer;
  EXPECT_EQ(encode_efficient_float(writer, std::numeric_limits<float>::infinity()).error().code, Errc::Invalid);
  EXPECT_EQ(encode_efficient_float(writer, std::numeric_limits<float>::quiet_NaN()).error().code, Errc::Invalid);
}

TEST(BifsQuantEfficientFloat, ReadSFFloatFollowsTheQP) {
  QuantizationParameters efficient;
  efficient.use_efficient_coding = true;
  BitWriter writer;
  ASSERT_TRUE(write_sffloat(writer, 1.0f, &efficient).ok());
  ASSERT_TRUE(write_sffloat(writer, 1.0f, nullptr).ok());
  const QuantizationParameters plain;
  ASSERT_TRUE(write_sffloat(writer, 1.0f, &plain).ok());
  EXPECT_EQ(writer.bit_count(), 8u + 32u + 32u);
  const auto bytes = writer.take();
  BitReader reader(bytes);
  EXPECT_EQ(*read_sffloat(reader, &efficient), 1.0f);
  EXPECT_EQ(*read_sffloat(reader, nullptr), 1.0f);
  EXPECT_EQ(*read_sffloat(reader, &plain), 1.0f);
  EXPECT_EQ(read_sffloat(reader, nullptr).error().code, Errc::Truncated);
}

// ---------------------------------------------------------------------------------------------
// The QP scope (bifs.md §6.1).

QuantizationParameters tagged(std::int32_t tag, bool is_local = false) {
  QuantizationParameters qp;
  qp.color_bits = tag;  // tells the QPs apart
  qp.is_local = is_local;
  return qp;
}
std::int32_t active_tag(const QuantizerStack& stack) {
  const QuantizationParameters* qp = stack.active();
  return qp == nullptr ? 0 : qp->color_bits;
}

TEST(BifsQuantStack, SiblingScope) {
  QuantizerStack stack;
  EXPECT_EQ(stack.active(), nullptr);
  stack.on_list_begin();
  EXPECT_EQ(active_tag(stack), 0);  // item 0: a plain node
  stack.on_sibling_done();
  stack.on_node_decoded_in_list(tagged(1));  // item 1: the QP
  stack.on_sibling_done();
  EXPECT_EQ(active_tag(stack), 1);  // items 2 and 3
  stack.on_sibling_done();
  EXPECT_EQ(active_tag(stack), 1);
  stack.on_sibling_done();
  stack.on_list_end();
  EXPECT_EQ(stack.active(), nullptr);  // the list ended
}

TEST(BifsQuantStack, IsLocalIsTheNextSiblingOnly) {
  QuantizerStack stack;
  stack.on_list_begin();
  stack.on_node_decoded_in_list(tagged(1, true));
  stack.on_sibling_done();
  EXPECT_EQ(active_tag(stack), 1);  // the next sibling (and its subtree)
  {
    auto inner = stack.open_list();  // a list inside that sibling
    stack.on_sibling_done();
    EXPECT_EQ(active_tag(stack), 1);
  }
  stack.on_sibling_done();
  EXPECT_EQ(active_tag(stack), 0);  // the one after
  stack.on_list_end();
}

TEST(BifsQuantStack, NestedListsRestoreAndInnermostWins) {
  QuantizerStack stack;
  stack.set_global(tagged(9));
  EXPECT_EQ(active_tag(stack), 9);
  stack.on_list_begin();
  stack.on_node_decoded_in_list(tagged(1));
  stack.on_sibling_done();
  const QuantizationParameters* outer = stack.active();
  EXPECT_EQ(active_tag(stack), 1);
  stack.on_list_begin();  // Group { children [ QP2 X ] }
  EXPECT_EQ(active_tag(stack), 1);
  stack.on_node_decoded_in_list(tagged(2));
  stack.on_sibling_done();
  EXPECT_EQ(active_tag(stack), 2);  // innermost wins, no accumulation
  stack.on_list_begin();            // deeper: still QP2; the outer pointer stays valid
  EXPECT_EQ(active_tag(stack), 2);
  EXPECT_EQ(outer->color_bits, 1);
  stack.on_list_end();
  stack.on_sibling_done();
  stack.on_list_end();
  EXPECT_EQ(active_tag(stack), 1);  // restored
  stack.on_sibling_done();
  // A second QP in the same list replaces the first.
  stack.on_node_decoded_in_list(tagged(3));
  stack.on_sibling_done();
  EXPECT_EQ(active_tag(stack), 3);
  // A local QP in an inner list falls back to the outer one.
  stack.on_list_begin();
  stack.on_node_decoded_in_list(tagged(4, true));
  stack.on_sibling_done();
  EXPECT_EQ(active_tag(stack), 4);
  stack.on_sibling_done();
  EXPECT_EQ(active_tag(stack), 3);
  stack.on_list_end();
  stack.on_list_end();
  EXPECT_EQ(active_tag(stack), 9);  // the GlobalQuantizer
  stack.set_global(std::nullopt);
  EXPECT_EQ(stack.active(), nullptr);
}

TEST(BifsQuantStack, GpacVectorQuirk) {
  QuantizerStack gpac({.gpac_missing_bounds = false, .gpac_vector_ignores_is_local = true});
  gpac.on_list_begin(QuantizerStack::ListCoding::Vector);
  gpac.on_node_decoded_in_list(tagged(1, true));
  gpac.on_sibling_done();
  gpac.on_sibling_done();
  EXPECT_EQ(active_tag(gpac), 1);  // isLocal ignored in a vector
  gpac.on_list_end();
  gpac.on_list_begin(QuantizerStack::ListCoding::List);
  gpac.on_node_decoded_in_list(tagged(1, true));
  gpac.on_sibling_done();
  gpac.on_sibling_done();
  EXPECT_EQ(active_tag(gpac), 0);  // but honoured in a list
  gpac.on_list_end();
}

// ---------------------------------------------------------------------------------------------
// The QuantizationParameter node.

TEST(BifsQuantParameters, FromNode) {
  SceneGraph graph;
  const NodePtr node = graph.create_node("QuantizationParameter").value();
  const QuantizationParameters defaults = QuantizationParameters::from_node(*node);
  const QuantizationParameters expected;
  EXPECT_EQ(defaults.is_local, false);
  EXPECT_EQ(defaults.position3d_quant, false);
  EXPECT_EQ(defaults.position3d_min, expected.position3d_min);
  EXPECT_EQ(defaults.position3d_max, expected.position3d_max);
  EXPECT_EQ(defaults.position3d_bits, 16);
  EXPECT_EQ(defaults.color_quant, true);
  EXPECT_EQ(defaults.color_bits, 8);
  EXPECT_EQ(defaults.texture_coordinate_bits, 16);
  EXPECT_EQ(defaults.angle_max, 6.2831853f);
  EXPECT_EQ(defaults.scale_max, std::numeric_limits<float>::infinity());
  EXPECT_EQ(defaults.key_quant, true);
  EXPECT_EQ(defaults.normal_quant, true);
  EXPECT_EQ(defaults.normal_bits, 8);
  EXPECT_EQ(defaults.size_quant, false);
  EXPECT_EQ(defaults.use_efficient_coding, false);

  const auto set = [&](std::string_view name, FieldValue value) {
    ASSERT_TRUE(node->set(*node->field_index(name), std::move(value)).ok()) << name;
  };
  set("isLocal", true);
  set("position3DQuant", true);
  set("position3DMin", Vec3f{-1, -2, -3});
  set("position3DMax", Vec3f{1, 2, 3});
  set("position3DNbBits", std::int32_t{12});
  set("position2DMin", Vec2f{-5, -6});
  set("sizeMax", 40.0f);
  set("normalNbBits", std::int32_t{10});
  set("useEfficientCoding", true);
  const QuantizationParameters qp = QuantizationParameters::from_node(*node);
  EXPECT_TRUE(qp.is_local);
  EXPECT_TRUE(qp.position3d_quant);
  EXPECT_EQ(qp.position3d_min, (Vec3f{-1, -2, -3}));
  EXPECT_EQ(qp.position3d_max, (Vec3f{1, 2, 3}));
  EXPECT_EQ(qp.position3d_bits, 12);
  EXPECT_EQ(qp.position2d_min, (Vec2f{-5, -6}));
  EXPECT_EQ(qp.size_max, 40.0f);
  EXPECT_EQ(qp.normal_bits, 10);
  EXPECT_TRUE(qp.use_efficient_coding);
}

// ---------------------------------------------------------------------------------------------
// Missing bounds (bifs.md §10.5).

TEST(BifsQuantMissingBounds, FaceDefTransformDefaultAndGpac) {
  const FieldSpec& scale_def = field("FaceDefTransform", "scaleDef");
  ASSERT_EQ(scale_def.quant_category, 7);
  const QuantField quant = QuantField::of(scale_def);
  EXPECT_TRUE(quant.bounds_missing);
  QuantizationParameters qp;
  qp.scale_quant = true;
  qp.scale_min = -2;
  qp.scale_max = 4;
  qp.scale_bits = 3;
  // bifs.md's (-inf, +inf): the QP range.
  const QuantOptions standard{.gpac_missing_bounds = false};
  const Vec3f v = std::get<Vec3f>(decode_ok("000 111 001", quant, FieldType::SFVec3f, qp, {}, standard));
  EXPECT_EQ(v, (Vec3f{-2, 4, -2 + 6.0f / 7.0f}));
  // GPAC, the default (DECISIONS.md D7): [0,0] from the generated table, so the range collapses to 0..0.
  const QuantOptions gpac;
  const Vec3f g = std::get<Vec3f>(decode_ok("000 111 001", quant, FieldType::SFVec3f, qp));
  EXPECT_EQ(g, (Vec3f{0, 0, 0}));
  // translationDef (category 1) likewise.
  QuantizationParameters pos = position3d(-1, 1, 2);
  const QuantField translation = QuantField::of(field("FaceDefTransform", "translationDef"));
  EXPECT_EQ(std::get<Vec3f>(decode_ok("00 11 01", translation, FieldType::SFVec3f, pos, {}, gpac)), (Vec3f{0, 0, 0}));
  EXPECT_EQ(std::get<Vec3f>(decode_ok("00 11 01", translation, FieldType::SFVec3f, pos, {}, standard)),
            (Vec3f{-1, 1, -1 + 2.0f / 3.0f}));
  // "(-I,+I)" is not "missing": Transform.translation keeps the QP range under the GPAC switch.
  EXPECT_FALSE(QuantField::of(field("Transform", "translation")).bounds_missing);
  EXPECT_EQ(std::get<Vec3f>(decode_ok("00 11 01", QuantField::of(field("Transform", "translation")), FieldType::SFVec3f,
                                      pos, {}, gpac)),
            (Vec3f{-1, 1, -1 + 2.0f / 3.0f}));
}

TEST(BifsQuantMissingBounds, ListMatchesTheTables) {
  // Every table field flagged as bound-less has a linear category and no finite bound; the two
  // face fields of §10.5 are among them.
  std::size_t flagged = 0;
  for (NodeTag tag = 0; tag < node_count(); ++tag)
    for (const FieldSpec& spec : node(tag).fields) {
      if (!QuantField::of(spec).bounds_missing) continue;
      ++flagged;
      const unsigned category = spec.quant_category;
      EXPECT_TRUE((category >= 1 && category <= 8) || category == 11 || category == 12)
          << node(tag).name << "." << spec.name;
      EXPECT_FALSE(spec.bounds.has_min || spec.bounds.has_max) << node(tag).name << "." << spec.name;
    }
  EXPECT_EQ(flagged, 28u);
}

}  // namespace
}  // namespace m4f::bifs
