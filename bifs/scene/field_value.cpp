// Empty and table-default field values (ISO/IEC 14496-1 §9 field types; bifs.md §9, §10.4, §12).
#include "bifs/scene/field_value.hpp"

#include "bifs/scene/node.hpp"

#include <array>
#include <cmath>
#include <span>
#include <string_view>
#include <utility>

namespace m4f::bifs {
namespace {

template <std::size_t... I>
constexpr auto make_empty_table(std::index_sequence<I...>) {
  return std::array<FieldValue (*)(), sizeof...(I)>{
      +[]() -> FieldValue { return FieldValue(std::in_place_index<I>); }...};
}
constexpr auto kEmpty = make_empty_table(std::make_index_sequence<std::variant_size_v<FieldValue>>());

// Reads the template numbers of one SF item at a time; missing components read as 0, which the
// generator never produces (it checks the arity), so no default is ever silently invented.
class Numbers {
 public:
  explicit Numbers(std::span<const double> numbers) : numbers_(numbers) {}
  bool done() const { return next_ >= numbers_.size(); }
  double next() { return next_ < numbers_.size() ? numbers_[next_++] : 0.0; }
  float next_float() { return static_cast<float>(next()); }

 private:
  std::span<const double> numbers_;
  std::size_t next_ = 0;
};

std::int32_t to_int32(double number) {
  if (std::isinf(number)) return kUnsetInt32;
  return static_cast<std::int32_t>(std::lround(number));
}

Image read_image(Numbers& in) {
  Image image;
  image.width = static_cast<std::uint16_t>(in.next());
  image.height = static_cast<std::uint16_t>(in.next());
  image.components = static_cast<std::uint8_t>(in.next());
  const std::size_t count = std::size_t(image.width) * image.height;
  image.pixels.reserve(count * image.components);
  for (std::size_t i = 0; i < count; ++i) {
    const auto packed = static_cast<std::uint32_t>(in.next());
    for (int c = image.components - 1; c >= 0; --c) image.pixels.push_back(std::uint8_t(packed >> (8 * c)));
  }
  return image;
}

// One SF value of `type` from the numbers (string types are handled by the caller).
template <class T>
T read_single(Numbers& in) {
  if constexpr (std::is_same_v<T, bool>) return in.next() != 0;
  else if constexpr (std::is_same_v<T, float>) return in.next_float();
  else if constexpr (std::is_same_v<T, double>) return in.next();
  else if constexpr (std::is_same_v<T, std::int32_t>) return to_int32(in.next());
  else if constexpr (std::is_same_v<T, Vec2f>) return Vec2f{in.next_float(), in.next_float()};
  else if constexpr (std::is_same_v<T, Vec3f>) return Vec3f{in.next_float(), in.next_float(), in.next_float()};
  else if constexpr (std::is_same_v<T, Vec4f>)
    return Vec4f{in.next_float(), in.next_float(), in.next_float(), in.next_float()};
  else if constexpr (std::is_same_v<T, Color>) return Color{in.next_float(), in.next_float(), in.next_float()};
  else if constexpr (std::is_same_v<T, Rotation>)
    return Rotation{in.next_float(), in.next_float(), in.next_float(), in.next_float()};
  else if constexpr (std::is_same_v<T, Image>) return read_image(in);
  else return T{};  // node, command buffer and attribute references default to empty
}

template <class T>
T from_string(std::string_view text) {
  if constexpr (std::is_same_v<T, std::string>) return std::string(text);
  else if constexpr (std::is_same_v<T, Url>) return Url{false, 0, std::string(text)};
  else if constexpr (std::is_same_v<T, ScriptSource>) return ScriptSource{std::string(text)};
  else return T{};
}

template <class T>
constexpr bool kIsStringLike = std::is_same_v<T, std::string> || std::is_same_v<T, Url> ||
                               std::is_same_v<T, ScriptSource>;

}  // namespace

FieldValue empty_value(FieldType type) { return kEmpty[value_index(type)](); }

FieldValue default_value(const FieldSpec& spec) {
  FieldValue value = empty_value(spec.type);
  if (spec.event == EventKind::EventIn || spec.event == EventKind::EventOut) return value;
  std::visit(
      [&](auto& slot) {
        using V = std::decay_t<decltype(slot)>;
        if constexpr (is_mf_v<V>) {
          using T = typename V::value_type;
          if constexpr (kIsStringLike<T>) {
            for (std::string_view text : spec.default_strings) slot.push_back(from_string<T>(text));
          } else {
            Numbers in(spec.default_numbers);
            while (!in.done()) slot.push_back(read_single<T>(in));
          }
        } else if constexpr (kIsStringLike<V>) {
          if (!spec.default_strings.empty()) slot = from_string<V>(spec.default_strings.front());
        } else {
          Numbers in(spec.default_numbers);
          if (!in.done()) slot = read_single<V>(in);
        }
      },
      value);
  return value;
}

namespace {

std::string url_text(const Url& url) { return url.is_od ? "od:" + std::to_string(url.od_id) : url.url; }

}  // namespace

FieldValue bound_value(const FieldValue& value, FieldType to) {
  const FieldType from = type_of(value);
  if (from == to) return value;
  if (!is_bindable(from, to)) detail::precondition_failed("bound_value between types IS cannot bind");
  switch (from) {
    case FieldType::SFString: return FieldValue(Url{false, 0, std::get<std::string>(value)});
    case FieldType::SFUrl: return FieldValue(url_text(std::get<Url>(value)));
    case FieldType::MFString: {
      std::vector<Url> urls;
      for (const std::string& text : std::get<std::vector<std::string>>(value)) urls.push_back(Url{false, 0, text});
      return FieldValue(std::move(urls));
    }
    default: {
      std::vector<std::string> texts;
      for (const Url& url : std::get<std::vector<Url>>(value)) texts.push_back(url_text(url));
      return FieldValue(std::move(texts));
    }
  }
}

}  // namespace m4f::bifs
