// Field values of the BIFS scene graph: one C++ type per SF/MF field type of node_tables.hpp
// (ISO/IEC 14496-1 §9 field types; VRML97 §5 field semantics; coding in ../shared/spec/bifs.md §5.2).
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "bifs/tables/node_tables.hpp"

namespace m4f::bifs {

class Node;
// DEF/USE shares one node between parents, so nodes are reference counted.
using NodePtr = std::shared_ptr<Node>;

struct Vec2f {
  float x = 0, y = 0;
  bool operator==(const Vec2f&) const = default;
};
struct Vec3f {
  float x = 0, y = 0, z = 0;
  bool operator==(const Vec3f&) const = default;
};
struct Vec4f {
  float x = 0, y = 0, z = 0, w = 0;
  bool operator==(const Vec4f&) const = default;
};
struct Color {
  float r = 0, g = 0, b = 0;
  bool operator==(const Color&) const = default;
};
// Axis x, y, z, then the angle in radians, in coding order (bifs.md §5.2). The default is the
// identity rotation VRML97 uses (0 0 1 0).
struct Rotation {
  float x = 0, y = 0, z = 1, angle = 0;
  bool operator==(const Rotation&) const = default;
};
// `pixels` holds width·height·components bytes, row by row, components in coding order.
struct Image {
  std::uint16_t width = 0, height = 0;
  std::uint8_t components = 0;  // 0 only for the empty image; 1..4 otherwise
  std::vector<std::uint8_t> pixels;
  bool operator==(const Image&) const = default;
};
// An SFURL item: an object descriptor id (isOD) or a URL string (bifs.md §5.2).
struct Url {
  bool is_od = false;
  std::uint16_t od_id = 0;  // 10 bits when coded
  std::string url;
  bool operator==(const Url&) const = default;
};
// An embedded command frame kept as coded bytes: it is decoded when the node (Conditional,
// CommandBuffer users) fires, in the context of that moment, so the graph only stores it.
struct CommandBuffer {
  std::vector<std::uint8_t> bytes;
  bool operator==(const CommandBuffer&) const = default;
};
// A Script url item: the script's source text ("javascript: …") or its address. Scripts are
// stored, never executed.
struct ScriptSource {
  std::string text;
  bool operator==(const ScriptSource&) const = default;
};
// A reference to one field of a DEF'd node (BIFS v5+ Storage). `field` is the ALL index.
struct AttrRef {
  std::uint32_t node_id = 0;
  std::uint16_t field = 0;
  bool operator==(const AttrRef&) const = default;
};

// The variant's alternatives follow FieldType: index k < 16 is SF type k, index 16 + k is the
// MF type k + kMultiple, so type_of() is a table look-up and never a switch to keep in sync.
// Equality of SFNode/MFNode values is node identity, as DEF/USE means.
using FieldValue = std::variant<
    bool, float, double, std::int32_t, std::string, Vec3f, Vec2f, Color, Rotation, Image, NodePtr, Url,
    CommandBuffer, ScriptSource, Vec4f, AttrRef,
    std::vector<bool>, std::vector<float>, std::vector<double>, std::vector<std::int32_t>,
    std::vector<std::string>, std::vector<Vec3f>, std::vector<Vec2f>, std::vector<Color>,
    std::vector<Rotation>, std::vector<Image>, std::vector<NodePtr>, std::vector<Url>,
    std::vector<CommandBuffer>, std::vector<ScriptSource>, std::vector<Vec4f>, std::vector<AttrRef>>;

inline constexpr std::size_t kSingleTypeCount = 16;
static_assert(std::variant_size_v<FieldValue> == 2 * kSingleTypeCount);

constexpr std::size_t value_index(FieldType type) {
  const auto code = std::size_t(std::uint8_t(type));
  return is_multiple(type) ? kSingleTypeCount + (code - kMultiple) : code;
}
constexpr FieldType type_at(std::size_t index) {
  return index < kSingleTypeCount ? FieldType(index) : FieldType(index - kSingleTypeCount + kMultiple);
}
static_assert(value_index(FieldType::MFAttrRef) == 2 * kSingleTypeCount - 1);
static_assert(type_at(value_index(FieldType::MFNode)) == FieldType::MFNode);

// The C++ type that holds a value of field type T: value_t<FieldType::SFVec3f> is Vec3f.
template <FieldType T>
using value_t = std::variant_alternative_t<value_index(T), FieldValue>;
static_assert(std::is_same_v<value_t<FieldType::SFScript>, ScriptSource>);
static_assert(std::is_same_v<value_t<FieldType::MFVec4f>, std::vector<Vec4f>>);

namespace detail {
template <class T>
struct IsVector : std::false_type {};
template <class T>
struct IsVector<std::vector<T>> : std::true_type {};
}  // namespace detail
// True for the MF alternatives of FieldValue.
template <class T>
inline constexpr bool is_mf_v = detail::IsVector<T>::value;

inline FieldType type_of(const FieldValue& value) { return type_at(value.index()); }
constexpr bool is_node_type(FieldType type) { return single_of(type) == FieldType::SFNode; }

// FAP fields default to +I, "not set" (bifs.md §10.4). An SFInt32 +I default is stored as
// 0x80000000, the value GPAC stores (FAP_Create), so a GPAC-coded 32-bit "unset" decodes to the
// same sentinel and round trips bit for bit; no FAP can take that value.
inline constexpr std::int32_t kUnsetInt32 = std::numeric_limits<std::int32_t>::min();
constexpr bool is_unset_fap(std::int32_t value) { return value == kUnsetInt32; }

// The value a field of this type holds when nothing is known: false, 0, "", identity rotation,
// NULL node, empty list.
FieldValue empty_value(FieldType type);

// The number of items of an MF value; 1 for an SF value.
inline std::size_t mf_size(const FieldValue& value) {
  return std::visit(
      [](const auto& slot) -> std::size_t {
        if constexpr (is_mf_v<std::decay_t<decltype(slot)>>) return slot.size();
        else return 1;
      },
      value);
}

// String and URL fields bind to each other through IS (GPAC accepts an MFURL body field IS an
// MFString interface field): the text is the URL, and an OD URL's text is "od:<id>".
constexpr bool is_string_or_url(FieldType type) {
  return single_of(type) == FieldType::SFString || single_of(type) == FieldType::SFUrl;
}
constexpr bool is_bindable(FieldType from, FieldType to) {
  return from == to || (is_multiple(from) == is_multiple(to) && is_string_or_url(from) && is_string_or_url(to));
}
// `value` as a value of type `to`; precondition: is_bindable(type_of(value), to).
FieldValue bound_value(const FieldValue& value, FieldType to);

// The table default of a field (FieldSpec::default_numbers/default_strings, bifs.md §12): numbers
// are split into components by the field type; an SFImage's pixels are packed integers as in
// VRML97 (most significant byte = first component); ±infinity for SFInt32 is kUnsetInt32;
// eventIn/eventOut fields get empty_value().
FieldValue default_value(const FieldSpec& spec);

}  // namespace m4f::bifs
