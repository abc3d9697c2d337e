// BIFS quantisation (ISO/IEC 14496-1 §9.3.x; ../shared/spec/bifs.md §5.2, §6, §10.3-§10.5).
// Follows GPAC gpac/gpac:src/bifs/unquantize.c (Q_IsTypeOn, Q_InverseQuantize, Q_DecFloat,
// Q_DecInt, Q_DecCoordOnUnitSphere, Q_DecNormal, Q_DecRotation, gf_bifs_dec_mantissa_float,
// gf_bifs_dec_qp14_*), quantize.c (Q_Quantize, gf_bifs_enc_mantissa_float) and field_decode.c
// (QP scope in BD_DecMFFieldList/Vec). Arithmetic is float with the transcendental functions in
// double, as GPAC's default build (Fixed = float, gf_tan(x) = (float)tan(x)) computes it, so that
// decoded values are bit-identical to GPAC's wherever GPAC is right.
#include "bifs/quant/quantizer.hpp"

#include <algorithm>
#include <bit>
#include <cfloat>
#include <cmath>
#include <cstdlib>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include <fmt/format.h>

#include "bifs/scene/node.hpp"

namespace m4f::bifs {

using systems::BitReader;
using systems::BitWriter;
using systems::Errc;
using systems::Result;

namespace {

// GPAC's GF_PI (3.1415926535898f) is the float nearest to pi.
constexpr float kPi = 3.1415926535898f;
constexpr float kInf = std::numeric_limits<float>::infinity();

// C's tan/sqrt/... on a float argument compute in double; std:: would pick the float overloads.
float f_tan(float x) { return static_cast<float>(std::tan(static_cast<double>(x))); }
float f_atan(float x) { return static_cast<float>(std::atan(static_cast<double>(x))); }
float f_sqrt(float x) { return static_cast<float>(std::sqrt(static_cast<double>(x))); }
float f_sin(float x) { return static_cast<float>(std::sin(static_cast<double>(x))); }
float f_cos(float x) { return static_cast<float>(std::cos(static_cast<double>(x))); }
float f_acos(float x) { return static_cast<float>(std::acos(static_cast<double>(x))); }

systems::Error invalid(const BitReader& reader, std::string message) {
  return systems::make_error(Errc::Invalid, std::move(message), reader.file_bit_offset());
}
systems::Error truncated(const BitReader& reader, std::string_view what) {
  return systems::make_error(Errc::Truncated, fmt::format("{} runs past the end of the data", what),
                             reader.file_bit_offset());
}
systems::Error invalid_value(std::string message) { return systems::make_error(Errc::Invalid, std::move(message)); }

constexpr std::uint32_t top_code(unsigned bits) {
  return bits >= 32 ? 0xFFFFFFFFu : (std::uint32_t{1} << bits) - 1;
}

// Bound-less linear-category fields of bifs/spec/nodes.txt (empty bounds cell), which GPAC's
// generated *_get_aq_info leave at 0/0. The generated tables record both "no bounds" and
// "(-I,+I)" as has_min = has_max = false, so they are named here; a unit test checks the list
// against the tables.
struct NamedField {
  std::string_view node, field;
};
constexpr NamedField kBoundlessLinearFields[] = {
    {"FaceDefTransform", "scaleDef"}, {"FaceDefTransform", "translationDef"},
    {"MeshGrid", "nLevels"}, {"MeshGrid", "nSlices"},
    {"PositionAnimator", "fromTo"}, {"PositionAnimator", "key"}, {"PositionAnimator", "keySpline"},
    {"PositionAnimator", "keyValue"},
    {"PositionAnimator2D", "fromTo"}, {"PositionAnimator2D", "key"}, {"PositionAnimator2D", "keySpline"},
    {"PositionAnimator2D", "keyValue"},
    {"ProceduralTexture", "color"},
    {"SBBone", "center"}, {"SBBone", "endpoint"}, {"SBBone", "scale"}, {"SBBone", "translation"},
    {"SBMuscle", "radius"}, {"SBSegment", "centerOfMass"},
    {"SBSite", "center"}, {"SBSite", "scale"}, {"SBSite", "translation"},
    {"SBSkinnedModel", "center"}, {"SBSkinnedModel", "scale"}, {"SBSkinnedModel", "translation"},
    {"ScalarAnimator", "fromTo"}, {"ScalarAnimator", "key"}, {"ScalarAnimator", "keySpline"},
};

bool bounds_missing_in_templates(const FieldSpec& spec) {
  static const std::vector<const FieldSpec*> fields = [] {
    std::vector<const FieldSpec*> found;
    for (const NamedField& named : kBoundlessLinearFields) {
      const NodeSpec* node_spec = node_by_name(named.node);
      const FieldSpec* field = node_spec == nullptr ? nullptr : node_spec->field_by_name(named.field);
      if (field != nullptr) found.push_back(field);
    }
    return found;
  }();
  return std::find(fields.begin(), fields.end(), &spec) != fields.end();
}

bool quantisable_type(FieldType sf_type) {
  switch (sf_type) {
    case FieldType::SFInt32:
    case FieldType::SFFloat:
    case FieldType::SFRotation:
    case FieldType::SFVec2f:
    case FieldType::SFVec3f:
    case FieldType::SFColor:
      return true;
    default:
      return false;
  }
}

unsigned component_count(FieldType sf_type) {
  switch (sf_type) {
    case FieldType::SFFloat: return 1;
    case FieldType::SFVec2f: return 2;
    case FieldType::SFVec3f:
    case FieldType::SFColor: return 3;
    default: return 0;
  }
}

// Both sides of the unit-cube mapping (Q_DecCoordOnUnitSphere): `count` components (2 for
// normals, 3 for rotations) around the face `orientation` of a (count+1)-cube.
Result<void> decode_on_unit_sphere(BitReader& reader, unsigned bits, unsigned count, float direction,
                                   unsigned orientation, float* out) {
  const std::int64_t half = std::int64_t{1} << (bits - 1);
  float tangent[3]{};
  float delta = 1.0f;
  for (unsigned i = 0; i < count; ++i) {
    const std::int64_t code = static_cast<std::int64_t>(reader.read(bits)) - half;
    // GPAC's float build keeps the sign in a u32 and so scales negative components by 2^32;
    // the formula of bifs.md §6.3 (and GPAC's fixed-point build) is sign(c)·InvQ(|c|).
    const float magnitude = inverse_quantize(0.0f, 1.0f, bits - 1, static_cast<std::uint32_t>(std::llabs(code)));
    const float x = code < 0 ? -magnitude : magnitude;
    tangent[i] = f_tan(kPi / 4 * x);
    delta += tangent[i] * tangent[i];
  }
  if (reader.failed()) return truncated(reader, "a quantised unit vector");
  delta = direction / f_sqrt(delta);
  out[orientation] = delta;
  for (unsigned i = 0; i < count; ++i) out[(orientation + i + 1) % (count + 1)] = tangent[i] * delta;
  return {};
}

// The mirror: the face is the largest component, whose sign the caller has made positive for
// rotations (q and -q are one rotation) or codes as the direction bit for normals. Each other
// component is (4/pi)·atan(c/c_face) in [-1, 1]. (GPAC's Q_EncCoordOnUnitSphere passes the
// atan2 arguments the other way round, which its own decoder does not invert.)
void encode_on_unit_sphere(BitWriter& writer, unsigned bits, unsigned count, unsigned orientation, const float* in) {
  const std::uint32_t half = std::uint32_t{1} << (bits - 1);
  for (unsigned i = 0; i < count; ++i) {
    const float x = 4.0f / kPi * f_atan(in[(orientation + i + 1) % (count + 1)] / in[orientation]);
    const std::uint32_t magnitude = quantize(0.0f, 1.0f, bits - 1, std::fabs(x));
    writer.write(x >= 0 ? half + magnitude : half - magnitude, bits);
  }
}

unsigned largest_component(const float* values, unsigned size) {
  unsigned best = 0;
  float largest = -FLT_MAX;
  for (unsigned i = 0; i < size; ++i) {
    if (std::fabs(values[i]) > largest) {  // the first of equal magnitudes, as GPAC
      largest = std::fabs(values[i]);
      best = i;
    }
  }
  return best;
}

Result<void> check_sphere_bits(unsigned bits) {
  // GPAC rejects 0 and > 32; 1 bit leaves InvQ no step (a division by zero in GPAC).
  if (bits < 2 || bits > 31) return invalid_value(fmt::format("normalNbBits {} is not in 2..31", bits));
  return {};
}

// gf_vec_norm in float.
Vec3f normalised(Vec3f v) {
  const float length = f_sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
  if (length == 0 || length == 1.0f) return v;
  const float inverse = 1.0f / length;
  return {v.x * inverse, v.y * inverse, v.z * inverse};
}

std::int64_t table_int_min(const QuantField& field) {
  return field.bounds.has_min ? static_cast<std::int64_t>(field.bounds.min) : 0;
}

Result<LinearRange> checked_range(const QuantField& field, FieldType sf_type, const QuantizationParameters& qp,
                                  const QuantOptions& options) {
  const auto range = linear_range(field, qp, options);
  if (!range) return invalid_value(fmt::format("category {} is off in the QP", field.category));
  if (range->bits > 31)
    return invalid_value(fmt::format("category {} nbBits {} is not in 0..31", field.category, range->bits));
  const unsigned count = component_count(sf_type);
  if (count == 0)
    return invalid_value(fmt::format("{} cannot take linear quantisation category {}", field_type_name(sf_type),
                                     field.category));
  for (unsigned i = 0; i < count; ++i)
    if (!std::isfinite(range->min[i]) || !std::isfinite(range->max[i]))
      return invalid_value(fmt::format("category {} has no finite range (QP min/max not set)", field.category));
  return *range;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

QuantizationParameters QuantizationParameters::from_node(const Node& node) {
  if (node.is_proto_instance() || node.type_name() != "QuantizationParameter")
    detail::precondition_failed(fmt::format("QuantizationParameters::from_node on {}", node.type_name()));
  QuantizationParameters qp;
  const auto get = [&node](std::string_view name, auto& out) {
    using T = std::remove_reference_t<decltype(out)>;
    if (const T* value = node.get_if<T>(name)) out = *value;
  };
  get("isLocal", qp.is_local);
  get("position3DQuant", qp.position3d_quant);
  get("position3DMin", qp.position3d_min);
  get("position3DMax", qp.position3d_max);
  get("position3DNbBits", qp.position3d_bits);
  get("position2DQuant", qp.position2d_quant);
  get("position2DMin", qp.position2d_min);
  get("position2DMax", qp.position2d_max);
  get("position2DNbBits", qp.position2d_bits);
  get("drawOrderQuant", qp.draw_order_quant);
  get("drawOrderMin", qp.draw_order_min);
  get("drawOrderMax", qp.draw_order_max);
  get("drawOrderNbBits", qp.draw_order_bits);
  get("colorQuant", qp.color_quant);
  get("colorMin", qp.color_min);
  get("colorMax", qp.color_max);
  get("colorNbBits", qp.color_bits);
  get("textureCoordinateQuant", qp.texture_coordinate_quant);
  get("textureCoordinateMin", qp.texture_coordinate_min);
  get("textureCoordinateMax", qp.texture_coordinate_max);
  get("textureCoordinateNbBits", qp.texture_coordinate_bits);
  get("angleQuant", qp.angle_quant);
  get("angleMin", qp.angle_min);
  get("angleMax", qp.angle_max);
  get("angleNbBits", qp.angle_bits);
  get("scaleQuant", qp.scale_quant);
  get("scaleMin", qp.scale_min);
  get("scaleMax", qp.scale_max);
  get("scaleNbBits", qp.scale_bits);
  get("keyQuant", qp.key_quant);
  get("keyMin", qp.key_min);
  get("keyMax", qp.key_max);
  get("keyNbBits", qp.key_bits);
  get("normalQuant", qp.normal_quant);
  get("normalNbBits", qp.normal_bits);
  get("sizeQuant", qp.size_quant);
  get("sizeMin", qp.size_min);
  get("sizeMax", qp.size_max);
  get("sizeNbBits", qp.size_bits);
  get("useEfficientCoding", qp.use_efficient_coding);
  return qp;
}

QuantField QuantField::of(const FieldSpec& spec) {
  return {spec.quant_category, spec.quant13_bits, spec.bounds, bounds_missing_in_templates(spec)};
}

QuantField QuantField::of(const FieldDecl& decl) {
  return {decl.quant_category, decl.quant13_bits, decl.bounds, false};
}

// ---------------------------------------------------------------------------------------------

void QuantizerStack::on_list_begin(ListCoding coding) { frames_.push_back(Frame{coding, std::nullopt, Local::None}); }

void QuantizerStack::on_node_decoded_in_list(const QuantizationParameters& qp) {
  if (frames_.empty()) detail::precondition_failed("QuantizerStack::on_node_decoded_in_list outside a list");
  Frame& frame = frames_.back();
  frame.qp = qp;  // a QP earlier in the same list is replaced, not stacked (GPAC qp_remove + qp_set)
  const bool local_ignored = options_.gpac_vector_ignores_is_local && frame.coding == ListCoding::Vector;
  frame.local = qp.is_local && !local_ignored ? Local::Pending : Local::None;
}

void QuantizerStack::on_sibling_done() {
  if (frames_.empty()) detail::precondition_failed("QuantizerStack::on_sibling_done outside a list");
  Frame& frame = frames_.back();
  if (frame.local == Local::Pending) {
    frame.local = Local::Armed;  // the QP item itself; the next sibling is the one it applies to
  } else if (frame.local == Local::Armed) {
    frame.qp.reset();
    frame.local = Local::None;
  }
}

void QuantizerStack::on_list_end() {
  if (frames_.empty()) detail::precondition_failed("QuantizerStack::on_list_end without a list");
  frames_.pop_back();
}

const QuantizationParameters* QuantizerStack::active() const {
  for (auto frame = frames_.rbegin(); frame != frames_.rend(); ++frame)
    if (frame->qp) return &*frame->qp;
  return global();
}

// ---------------------------------------------------------------------------------------------

QuantState::NodeMark QuantState::enter_node(bool is_coordinate, bool qp_active) {
  const NodeMark mark{!stored_, is_coordinate};
  if (is_coordinate && qp_active) storing_ = true;
  return mark;
}

void QuantState::leave_node(const NodeMark& mark, bool qp_active) {
  if (stored_ && mark.reset_on_exit) reset();
  if (mark.coordinate && qp_active) {
    if (storing_) stored_ = true;
    storing_ = false;
  }
}

void QuantState::on_mf_count(std::uint32_t count, bool qp_active) {
  if (!qp_active || !storing_ || stored_) return;
  num_coord_ = count;
}

void QuantState::on_coordinate_use(std::uint32_t point_count, bool qp_active) {
  if (!qp_active) return;
  storing_ = true;
  on_mf_count(point_count, qp_active);
  stored_ = true;
  storing_ = false;
}

// ---------------------------------------------------------------------------------------------

bool is_quantized(const QuantField& field, FieldType sf_type, const QuantizationParameters& qp) {
  if (!quantisable_type(sf_type)) return false;
  switch (QuantCategory(field.category)) {
    case QuantCategory::Position3D: return qp.position3d_quant;
    case QuantCategory::Position2D: return qp.position2d_quant;
    case QuantCategory::DrawOrder: return qp.draw_order_quant;
    case QuantCategory::Color: return qp.color_quant;
    case QuantCategory::TextureCoordinate: return qp.texture_coordinate_quant;
    case QuantCategory::Angle: return qp.angle_quant;
    case QuantCategory::Scale: return qp.scale_quant;
    case QuantCategory::InterpolatorKeys: return qp.key_quant;
    case QuantCategory::Normal:
    case QuantCategory::Rotation: return qp.normal_quant;
    case QuantCategory::Size3D:
    case QuantCategory::Size2D: return qp.size_quant;
    case QuantCategory::LinearScalar:
    case QuantCategory::CoordIndex:
    case QuantCategory::Reserved: return true;  // "cf specs, from here ALWAYS ON" (GPAC)
    case QuantCategory::None: break;
  }
  return false;
}

bool is_quantized(const FieldSpec& spec, const QuantizationParameters& qp) {
  return is_quantized(QuantField::of(spec), single_of(spec.type), qp);
}

std::optional<LinearRange> linear_range(const QuantField& field, const QuantizationParameters& qp,
                                        const QuantOptions& options) {
  const bool zero = options.gpac_missing_bounds && field.bounds_missing;
  const float table_min = zero ? 0.0f : field.bounds.has_min ? static_cast<float>(field.bounds.min) : -kInf;
  const float table_max = zero ? 0.0f : field.bounds.has_max ? static_cast<float>(field.bounds.max) : kInf;
  LinearRange range;
  const auto scalar = [&](bool on, std::int32_t bits, float min, float max) -> std::optional<LinearRange> {
    if (!on) return std::nullopt;
    range.bits = static_cast<unsigned>(bits);
    range.min.fill(std::max(table_min, min));
    range.max.fill(std::min(table_max, max));
    return range;
  };
  switch (QuantCategory(field.category)) {
    case QuantCategory::Position3D: {
      if (!qp.position3d_quant) return std::nullopt;
      range.bits = static_cast<unsigned>(qp.position3d_bits);
      const Vec3f& min = qp.position3d_min;
      const Vec3f& max = qp.position3d_max;
      range.min = {std::max(table_min, min.x), std::max(table_min, min.y), std::max(table_min, min.z)};
      range.max = {std::min(table_max, max.x), std::min(table_max, max.y), std::min(table_max, max.z)};
      return range;
    }
    case QuantCategory::Position2D: {
      if (!qp.position2d_quant) return std::nullopt;
      range.bits = static_cast<unsigned>(qp.position2d_bits);
      const Vec2f& min = qp.position2d_min;
      const Vec2f& max = qp.position2d_max;
      range.min = {std::max(table_min, min.x), std::max(table_min, min.y), table_min};
      range.max = {std::min(table_max, max.x), std::min(table_max, max.y), table_max};
      return range;
    }
    case QuantCategory::DrawOrder: return scalar(qp.draw_order_quant, qp.draw_order_bits, qp.draw_order_min, qp.draw_order_max);
    case QuantCategory::Color: return scalar(qp.color_quant, qp.color_bits, qp.color_min, qp.color_max);
    case QuantCategory::TextureCoordinate:
      return scalar(qp.texture_coordinate_quant, qp.texture_coordinate_bits, qp.texture_coordinate_min,
                    qp.texture_coordinate_max);
    case QuantCategory::Angle: return scalar(qp.angle_quant, qp.angle_bits, qp.angle_min, qp.angle_max);
    case QuantCategory::Scale: return scalar(qp.scale_quant, qp.scale_bits, qp.scale_min, qp.scale_max);
    case QuantCategory::InterpolatorKeys: return scalar(qp.key_quant, qp.key_bits, qp.key_min, qp.key_max);
    case QuantCategory::Size3D:
    case QuantCategory::Size2D: return scalar(qp.size_quant, qp.size_bits, qp.size_min, qp.size_max);
    default: return std::nullopt;
  }
}

float inverse_quantize(float min, float max, unsigned bits, std::uint32_t q) {
  const std::uint32_t top = top_code(bits);
  if (q == 0) return min;
  if (q == top) return max;
  return min + (max - min) * static_cast<float>(q) / static_cast<float>(top);
}

std::uint32_t quantize(float min, float max, unsigned bits, float value) {
  const std::uint32_t top = top_code(bits);
  if (value <= min) return 0;
  if (value >= max) return top;
  float scaled = value - min;
  scaled *= static_cast<float>(top);
  scaled /= max - min;
  // GPAC: FIX2INT(gf_floor(FLT2FIX(_v + 0.5))), the + 0.5 in double.
  const float rounded = static_cast<float>(static_cast<double>(scaled) + 0.5);
  return static_cast<std::uint32_t>(static_cast<float>(std::floor(static_cast<double>(rounded))));
}

unsigned coord_index_bits(std::uint32_t count) {
  return static_cast<unsigned>(std::ceil(std::log1p(static_cast<double>(count)) / std::log(2.0)));
}

// ---------------------------------------------------------------------------------------------

Result<Vec3f> decode_normal(BitReader& reader, unsigned bits) {
  M4F_TRY(check_sphere_bits(bits));
  const float direction = reader.read_bit() ? -1.0f : 1.0f;
  const auto orientation = static_cast<unsigned>(reader.read(2));
  if (reader.failed()) return truncated(reader, "a quantised normal");
  if (orientation == 3) return invalid(reader, "normal orientation 3 (only 0..2 exist)");
  float m[3]{};
  M4F_TRY(decode_on_unit_sphere(reader, bits, 2, direction, orientation, m));
  return normalised(Vec3f{m[0], m[1], m[2]});
}

Result<Rotation> decode_rotation(BitReader& reader, unsigned bits) {
  M4F_TRY(check_sphere_bits(bits));
  const auto orientation = static_cast<unsigned>(reader.read(2));
  float q[4]{};
  M4F_TRY(decode_on_unit_sphere(reader, bits, 3, 1.0f, orientation, q));
  // The clamp only matters where float rounding would give acos a NaN.
  const float angle = 2 * f_acos(std::clamp(q[0], -1.0f, 1.0f));
  const float half_sine = f_sin(angle / 2);
  if (std::fabs(half_sine) <= FLT_EPSILON) return Rotation{0, 0, 1, angle};
  return Rotation{q[1] / half_sine, q[2] / half_sine, q[3] / half_sine, angle};
}

Result<void> encode_normal(BitWriter& writer, unsigned bits, Vec3f normal) {
  M4F_TRY(check_sphere_bits(bits));
  if (!std::isfinite(normal.x) || !std::isfinite(normal.y) || !std::isfinite(normal.z) ||
      (normal.x == 0 && normal.y == 0 && normal.z == 0))
    return invalid_value("a quantised normal must be finite and non-zero");
  const Vec3f unit = normalised(normal);
  const float m[3]{unit.x, unit.y, unit.z};
  const unsigned orientation = largest_component(m, 3);
  writer.write_bit(!(m[orientation] > 0));
  writer.write(orientation, 2);
  encode_on_unit_sphere(writer, bits, 2, orientation, m);
  return {};
}

Result<void> encode_rotation(BitWriter& writer, unsigned bits, Rotation rotation) {
  M4F_TRY(check_sphere_bits(bits));
  if (!std::isfinite(rotation.x) || !std::isfinite(rotation.y) || !std::isfinite(rotation.z) ||
      !std::isfinite(rotation.angle))
    return invalid_value("a quantised rotation must be finite");
  // The unit quaternion, w first (GPAC gf_quat_from_rotation; a zero axis is the identity).
  float q[4]{1, 0, 0, 0};
  const float axis_length = f_sqrt(rotation.x * rotation.x + rotation.y * rotation.y + rotation.z * rotation.z);
  if (axis_length != 0) {
    const float s = f_sin(rotation.angle / 2);
    q[0] = f_cos(rotation.angle / 2);
    q[1] = s * rotation.x / axis_length;
    q[2] = s * rotation.y / axis_length;
    q[3] = s * rotation.z / axis_length;
    const float length = f_sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (float& c : q) c /= length;
  }
  const unsigned orientation = largest_component(q, 4);
  if (q[orientation] < 0)  // no direction bit: code -q, the same rotation
    for (float& c : q) c = -c;
  writer.write(orientation, 2);
  encode_on_unit_sphere(writer, bits, 3, orientation, q);
  return {};
}

// ---------------------------------------------------------------------------------------------

Result<float> decode_efficient_float(BitReader& reader) {
  const auto mantissa_length = static_cast<unsigned>(reader.read(4));
  if (mantissa_length == 0) {
    if (reader.failed()) return truncated(reader, "an efficient-coded SFFloat");
    return 0.0f;
  }
  const auto exponent_length = static_cast<unsigned>(reader.read(3));
  const auto sign = static_cast<std::uint32_t>(reader.read(1));
  const auto mantissa = static_cast<std::uint32_t>(reader.read(mantissa_length - 1));
  std::uint32_t exponent = 127;
  if (exponent_length > 0) {
    const bool negative = reader.read_bit();
    const auto magnitude = (std::uint32_t{1} << (exponent_length - 1)) + static_cast<std::uint32_t>(reader.read(exponent_length - 1));
    exponent = negative ? exponent - magnitude : exponent + magnitude;  // 0..254: lengths are <= 7
  }
  if (reader.failed()) return truncated(reader, "an efficient-coded SFFloat");
  // The coded mantissa is the top 14 bits of the IEEE fraction (GPAC: mantissa << 9).
  return std::bit_cast<float>(sign << 31 | (exponent & 0xFFu) << 23 | mantissa << 9);
}

Result<void> encode_efficient_float(BitWriter& writer, float value) {
  if (!std::isfinite(value)) return invalid_value(fmt::format("efficient float coding cannot hold {}", value));
  if (value == 0) {  // -0.0 too, as GPAC
    writer.write(0, 4);
    return {};
  }
  const auto bits = std::bit_cast<std::uint32_t>(value);
  const std::uint32_t sign = bits >> 31;
  const std::uint32_t mantissa = (bits & 0x007FFFFFu) >> 9;  // truncated, as GPAC
  int exponent = static_cast<int>((bits >> 23) & 0xFFu) - 127;
  std::uint32_t exponent_sign = 0;
  unsigned exponent_length = 0;
  if (exponent != 0) {
    if (exponent < 0) {
      exponent_sign = 1;
      exponent = -exponent;
    }
    // The leading 1 of |exponent| is implied by its length.
    const auto top_bit = static_cast<unsigned>(std::bit_width(static_cast<unsigned>(exponent)) - 1);
    exponent &= ~(1 << top_bit);
    exponent_length = top_bit + 1;
  }
  const auto mantissa_bits = static_cast<unsigned>(std::bit_width(mantissa));
  writer.write(mantissa_bits + 1, 4);
  writer.write(exponent_length, 3);
  writer.write(sign, 1);
  writer.write(mantissa, mantissa_bits);
  if (exponent_length > 0) {
    writer.write(exponent_sign, 1);
    writer.write(static_cast<std::uint32_t>(exponent), exponent_length - 1);
  }
  return {};
}

Result<float> read_sffloat(BitReader& reader, const QuantizationParameters* active) {
  if (active != nullptr && active->use_efficient_coding) return decode_efficient_float(reader);
  const auto bits = static_cast<std::uint32_t>(reader.read(32));
  if (reader.failed()) return truncated(reader, "an SFFloat");
  return std::bit_cast<float>(bits);
}

Result<void> write_sffloat(BitWriter& writer, float value, const QuantizationParameters* active) {
  if (active != nullptr && active->use_efficient_coding) return encode_efficient_float(writer, value);
  writer.write(std::bit_cast<std::uint32_t>(value), 32);
  return {};
}

// ---------------------------------------------------------------------------------------------

Result<FieldValue> decode_quantized(BitReader& reader, const QuantField& field, FieldType sf_type,
                                    const QuantizationParameters& qp, const QuantState& state,
                                    const QuantOptions& options) {
  const auto category = QuantCategory(field.category);
  switch (category) {
    case QuantCategory::LinearScalar:
    case QuantCategory::CoordIndex: {
      if (sf_type != FieldType::SFInt32)
        return invalid(reader, fmt::format("{} cannot take quantisation category {}", field_type_name(sf_type),
                                           field.category));
      unsigned bits = field.quant13_bits;
      if (category == QuantCategory::CoordIndex) {
        const auto count = state.coord_count();
        // GPAC: "the coord field is set after the index field, hence not decodable".
        if (!count) return invalid(reader, "a coordinate index comes before the Coordinate it indexes");
        bits = coord_index_bits(*count);
        if (bits == 0) return invalid(reader, "a coordinate index into an empty Coordinate");
      }
      const auto q = static_cast<std::int64_t>(reader.read(bits));
      if (reader.failed()) return truncated(reader, "a quantised SFInt32");
      // GPAC adds in 32-bit arithmetic: wrap as it does.
      return FieldValue(static_cast<std::int32_t>(static_cast<std::uint32_t>(table_int_min(field) + q)));
    }
    case QuantCategory::Normal: {
      if (sf_type != FieldType::SFVec3f) return invalid(reader, "normal quantisation on a field that is not SFVec3f");
      M4F_TRY_ASSIGN(const Vec3f normal, decode_normal(reader, static_cast<unsigned>(qp.normal_bits)));
      return FieldValue(normal);
    }
    case QuantCategory::Rotation: {
      if (sf_type != FieldType::SFRotation)
        return invalid(reader, "rotation quantisation on a field that is not SFRotation");
      M4F_TRY_ASSIGN(const Rotation rotation, decode_rotation(reader, static_cast<unsigned>(qp.normal_bits)));
      return FieldValue(rotation);
    }
    case QuantCategory::Reserved:
      return systems::make_error(Errc::Unsupported, "quantisation category 15 (reserved)", reader.file_bit_offset());
    case QuantCategory::None:
      return invalid(reader, "decode_quantized on a field of category 0");
    default:
      break;
  }
  if (field.category > 15) return invalid(reader, fmt::format("unknown quantisation category {}", field.category));
  auto range = checked_range(field, sf_type, qp, options);
  if (!range) {
    systems::Error error = std::move(range).error();
    error.bit_offset = reader.file_bit_offset();
    return error;
  }
  float v[3]{};
  for (unsigned i = 0; i < component_count(sf_type); ++i)
    v[i] = inverse_quantize(range->min[i], range->max[i], range->bits,
                            static_cast<std::uint32_t>(reader.read(range->bits)));
  if (reader.failed()) return truncated(reader, "a quantised value");
  switch (sf_type) {
    case FieldType::SFFloat: return FieldValue(v[0]);
    case FieldType::SFVec2f: return FieldValue(Vec2f{v[0], v[1]});
    case FieldType::SFVec3f: return FieldValue(Vec3f{v[0], v[1], v[2]});
    default: return FieldValue(Color{v[0], v[1], v[2]});  // checked_range allows no other type
  }
}

Result<FieldValue> decode_quantized(BitReader& reader, const FieldSpec& spec, FieldType sf_type,
                                    const QuantizationParameters& qp, const QuantState& state,
                                    const QuantOptions& options) {
  return decode_quantized(reader, QuantField::of(spec), sf_type, qp, state, options);
}

Result<void> encode_quantized(BitWriter& writer, const QuantField& field, const FieldValue& value,
                              const QuantizationParameters& qp, const QuantState& state, const QuantOptions& options) {
  const FieldType sf_type = type_of(value);
  const auto category = QuantCategory(field.category);
  switch (category) {
    case QuantCategory::LinearScalar:
    case QuantCategory::CoordIndex: {
      const auto* integer = std::get_if<std::int32_t>(&value);
      if (integer == nullptr)
        return invalid_value(fmt::format("{} cannot take quantisation category {}", field_type_name(sf_type),
                                         field.category));
      unsigned bits = field.quant13_bits;
      if (category == QuantCategory::CoordIndex) {
        const auto count = state.coord_count();
        if (!count) return invalid_value("a coordinate index needs the point count of its Coordinate first");
        bits = coord_index_bits(*count);
        if (bits == 0) return invalid_value("a coordinate index into an empty Coordinate");
      }
      const std::int64_t q = std::int64_t{*integer} - table_int_min(field);
      if (q < 0 || static_cast<std::uint64_t>(q) > top_code(bits))
        return invalid_value(fmt::format("{} is outside the {} values from {} that {} bits hold", *integer,
                                         std::uint64_t{top_code(bits)} + 1, table_int_min(field), bits));
      writer.write(static_cast<std::uint64_t>(q), bits);
      return {};
    }
    case QuantCategory::Normal: {
      const auto* normal = std::get_if<Vec3f>(&value);
      if (normal == nullptr) return invalid_value("normal quantisation on a value that is not SFVec3f");
      return encode_normal(writer, static_cast<unsigned>(qp.normal_bits), *normal);
    }
    case QuantCategory::Rotation: {
      const auto* rotation = std::get_if<Rotation>(&value);
      if (rotation == nullptr) return invalid_value("rotation quantisation on a value that is not SFRotation");
      return encode_rotation(writer, static_cast<unsigned>(qp.normal_bits), *rotation);
    }
    case QuantCategory::Reserved: return systems::make_error(Errc::Unsupported, "quantisation category 15 (reserved)");
    case QuantCategory::None: return invalid_value("encode_quantized on a field of category 0");
    default: break;
  }
  if (field.category > 15) return invalid_value(fmt::format("unknown quantisation category {}", field.category));
  M4F_TRY_ASSIGN(const LinearRange range, checked_range(field, sf_type, qp, options));
  float v[3]{};
  if (const auto* f = std::get_if<float>(&value)) {
    v[0] = *f;
  } else if (const auto* v2 = std::get_if<Vec2f>(&value)) {
    v[0] = v2->x;
    v[1] = v2->y;
  } else if (const auto* v3 = std::get_if<Vec3f>(&value)) {
    v[0] = v3->x;
    v[1] = v3->y;
    v[2] = v3->z;
  } else {
    const auto& color = std::get<Color>(value);  // checked_range allows no other type
    v[0] = color.r;
    v[1] = color.g;
    v[2] = color.b;
  }
  const unsigned count = component_count(sf_type);
  for (unsigned i = 0; i < count; ++i)
    if (std::isnan(v[i])) return invalid_value("a quantised value is NaN");
  for (unsigned i = 0; i < count; ++i) writer.write(quantize(range.min[i], range.max[i], range.bits, v[i]), range.bits);
  return {};
}

Result<void> encode_quantized(BitWriter& writer, const FieldSpec& spec, const FieldValue& value,
                              const QuantizationParameters& qp, const QuantState& state, const QuantOptions& options) {
  return encode_quantized(writer, QuantField::of(spec), value, qp, state, options);
}

}  // namespace m4f::bifs
