// BIFS quantisation (ISO/IEC 14496-1 §9.3.x "Quantization"; ../shared/spec/bifs.md §5.2, §6,
// §10.3-§10.5, data/bifs/quant_categories.csv): the QuantizationParameter node, its scope rules,
// the quantised coding of SF values (categories 1-15) and the "efficient" SFFloat coding.
// The standard's text was not available: the facts follow GPAC, gpac/gpac:src/bifs/unquantize.c,
// quantize.c and field_decode.c (QP stack, QP14 state), read for facts only. Where GPAC is wrong
// in its default float build (unit-sphere sign, encoder atan2 order) we follow the formulas of
// bifs.md §6.3; see the notes on decode_normal/encode_normal.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <limits>
#include <optional>
#include <utility>

#include "bifs/scene/field_value.hpp"
#include "bifs/tables/node_tables.hpp"
#include "systems/core/bit_reader.hpp"
#include "systems/core/bit_writer.hpp"
#include "systems/core/result.hpp"

namespace m4f::bifs {

class Node;
struct FieldDecl;

// The quant_cat column (bifs.md §6.2; GPAC quant.h QC_*).
enum class QuantCategory : std::uint8_t {
  None = 0, Position3D = 1, Position2D = 2, DrawOrder = 3, Color = 4, TextureCoordinate = 5, Angle = 6,
  Scale = 7, InterpolatorKeys = 8, Normal = 9, Rotation = 10, Size3D = 11, Size2D = 12, LinearScalar = 13,
  CoordIndex = 14, Reserved = 15,
};

struct QuantOptions {
  // bifs.md §10.5: a linear-category field with no bounds in the templates gets [0,0] as GPAC's
  // generated tables give it, instead of (-inf,+inf); the QP range then collapses to
  // max(0,QPmin)..min(0,QPmax). On by default: MP4Box, the encoder of such streams, quantises
  // against [0,0], and reads them back so (docs/DECISIONS.md D7).
  bool gpac_missing_bounds = true;
  // GPAC's BD_DecMFFieldVec tests isLocal only after the whole vector, so in a vector-coded MFNode
  // field an isLocal QP stays on for all following siblings. Off: isLocal means the next sibling.
  bool gpac_vector_ignores_is_local = false;
};

// The 40 fields of a QuantizationParameter node (bifs.md §6.1), defaults as in the node table.
// Bounds are float, as GPAC's Fixed is in its default build (Q_IsTypeOn compares them in float).
struct QuantizationParameters {
  static constexpr float kInf = std::numeric_limits<float>::infinity();

  bool is_local = false;
  bool position3d_quant = false;
  Vec3f position3d_min{-kInf, -kInf, -kInf}, position3d_max{kInf, kInf, kInf};
  std::int32_t position3d_bits = 16;
  bool position2d_quant = false;
  Vec2f position2d_min{-kInf, -kInf}, position2d_max{kInf, kInf};
  std::int32_t position2d_bits = 16;
  bool draw_order_quant = false;
  float draw_order_min = -kInf, draw_order_max = kInf;
  std::int32_t draw_order_bits = 8;
  bool color_quant = true;
  float color_min = 0, color_max = 1;
  std::int32_t color_bits = 8;
  bool texture_coordinate_quant = true;
  float texture_coordinate_min = 0, texture_coordinate_max = 1;
  std::int32_t texture_coordinate_bits = 16;
  bool angle_quant = true;
  float angle_min = 0, angle_max = 6.2831853f;
  std::int32_t angle_bits = 16;
  bool scale_quant = false;
  float scale_min = 0, scale_max = kInf;
  std::int32_t scale_bits = 8;
  bool key_quant = true;
  float key_min = 0, key_max = 1;
  std::int32_t key_bits = 8;
  bool normal_quant = true;  // also rotations (category 10)
  std::int32_t normal_bits = 8;
  bool size_quant = false;
  float size_min = 0, size_max = kInf;
  std::int32_t size_bits = 8;
  bool use_efficient_coding = false;

  // Precondition: `node` is a QuantizationParameter table node.
  static QuantizationParameters from_node(const Node& node);
};

// The quantisation facts of one field: from the node tables or from a PROTO/Script declaration.
struct QuantField {
  std::uint8_t category = 0;
  std::uint8_t quant13_bits = 0;
  Bounds bounds{};
  // The templates give no bounds at all (not "(-I,+I)"); only QuantOptions::gpac_missing_bounds
  // looks at it. The generated tables cannot tell the two apart, so quantizer.cpp lists them.
  bool bounds_missing = false;

  static QuantField of(const FieldSpec& spec);
  static QuantField of(const FieldDecl& decl);
};

// The QP scope of bifs.md §6.1, as GPAC's decoder keeps it (BD_DecMFFieldList/Vec,
// gf_bifs_dec_qp_set/remove): a QP decoded as an item of an MFNode list is active for the
// following siblings and their subtrees until the list ends; with isLocal only for the next
// sibling; a second QP in the same list replaces the first; the innermost active QP wins (no
// accumulation); with none, the GlobalQuantizer's QP. Decoder use, per MFNode field:
//   stack.on_list_begin(coding);
//   for each item { decode it (stack.active() is the QP for it and its subtree);
//                   if it is a QP: stack.on_node_decoded_in_list(QuantizationParameters::from_node(n));
//                   stack.on_sibling_done(); }     // after every item, the QP item included
//   stack.on_list_end();
// Pointers from active()/global() stay valid until the QP they point to is replaced or ends.
class QuantizerStack {
 public:
  enum class ListCoding : std::uint8_t { List, Vector };

  explicit QuantizerStack(QuantOptions options = {}) : options_(options) {}

  void set_global(std::optional<QuantizationParameters> qp) { global_ = std::move(qp); }  // GlobalQuantizer
  const QuantizationParameters* global() const { return global_ ? &*global_ : nullptr; }

  void on_list_begin(ListCoding coding = ListCoding::List);
  void on_node_decoded_in_list(const QuantizationParameters& qp);  // precondition: a list is open
  void on_sibling_done();                                          // precondition: a list is open
  void on_list_end();                                              // precondition: a list is open
  const QuantizationParameters* active() const;  // nullptr: no QP, fields are coded natively
  std::size_t open_lists() const { return frames_.size(); }
  void clear_lists() { frames_.clear(); }  // after a decoding error; keeps the global QP

  // on_list_begin/on_list_end in one object, for decoders that return early on errors.
  class ListScope {
   public:
    ListScope(QuantizerStack& stack, ListCoding coding) : stack_(&stack) { stack.on_list_begin(coding); }
    ~ListScope() { if (stack_ != nullptr) stack_->on_list_end(); }
    ListScope(const ListScope&) = delete;
    ListScope& operator=(const ListScope&) = delete;

   private:
    QuantizerStack* stack_;
  };
  [[nodiscard]] ListScope open_list(ListCoding coding = ListCoding::List) { return ListScope(*this, coding); }

 private:
  enum class Local : std::uint8_t { None, Pending, Armed };  // Pending: the QP item itself is not done
  struct Frame {
    ListCoding coding;
    std::optional<QuantizationParameters> qp;
    Local local = Local::None;
  };
  QuantOptions options_;
  std::optional<QuantizationParameters> global_;
  std::deque<Frame> frames_;  // a deque, so active() pointers survive nested lists
};

// The Coordinate point count that sizes category-14 indices (bifs.md §6.3), kept as GPAC does
// (gf_bifs_dec_qp14_*): a Coordinate/Coordinate2D decoded (or USEd) while a QP is active records
// the length of its MF field; the count lives until the node that was being decoded when no count
// was known ends (the geometry node holding the Coordinate).
class QuantState {
 public:
  struct NodeMark {
    bool reset_on_exit = false;
    bool coordinate = false;
  };
  // Around the body of every decoded node; is_coordinate for Coordinate and Coordinate2D.
  NodeMark enter_node(bool is_coordinate, bool qp_active);
  void leave_node(const NodeMark& mark, bool qp_active);
  // Each MF field decoded: a list at its end, a vector once its count is read.
  void on_mf_count(std::uint32_t count, bool qp_active);
  // USE of a Coordinate/Coordinate2D holding `point_count` points.
  void on_coordinate_use(std::uint32_t point_count, bool qp_active);

  void set_coord_count(std::uint32_t count) { num_coord_ = count; stored_ = true; storing_ = false; }
  void reset() { *this = QuantState{}; }
  std::optional<std::uint32_t> coord_count() const { return stored_ ? std::optional(num_coord_) : std::nullopt; }

 private:
  bool storing_ = false, stored_ = false;
  std::uint32_t num_coord_ = 0;
};

// Whether the field's SF values are coded quantised under `qp` (GPAC gf_bifs_dec_unquant_field's
// gate): a quantisable SF type (SFInt32, SFFloat, SFVec2f, SFVec3f, SFColor, SFRotation), a
// category other than 0, and the category enabled in the QP (1-12 by their xxxQuant flag, 9 and 10
// by normalQuant, 13-15 always: bifs.md §10.3). Without an active QP nothing is quantised.
bool is_quantized(const QuantField& field, FieldType sf_type, const QuantizationParameters& qp);
bool is_quantized(const FieldSpec& spec, const QuantizationParameters& qp);

// The effective range of a linear category (1-8, 11, 12), or nullopt when the QP disables it:
// per component max(QPmin, tableMin) .. min(QPmax, tableMax) (GPAC Q_IsTypeOn).
struct LinearRange {
  unsigned bits = 0;
  std::array<float, 3> min{}, max{};
};
std::optional<LinearRange> linear_range(const QuantField& field, const QuantizationParameters& qp,
                                        const QuantOptions& options = {});

// One quantised SF value (sf_type = the field's SF type). The value holds the SF alternative of
// FieldValue: float, std::int32_t, Vec2f, Vec3f, Color or Rotation. Precondition: is_quantized().
systems::Result<FieldValue> decode_quantized(systems::BitReader& reader, const QuantField& field, FieldType sf_type,
                                             const QuantizationParameters& qp, const QuantState& state,
                                             const QuantOptions& options = {});
systems::Result<FieldValue> decode_quantized(systems::BitReader& reader, const FieldSpec& spec, FieldType sf_type,
                                             const QuantizationParameters& qp, const QuantState& state,
                                             const QuantOptions& options = {});
// The mirror (linear values are clamped to the range; integers out of range are Invalid).
systems::Result<void> encode_quantized(systems::BitWriter& writer, const QuantField& field, const FieldValue& value,
                                       const QuantizationParameters& qp, const QuantState& state,
                                       const QuantOptions& options = {});
systems::Result<void> encode_quantized(systems::BitWriter& writer, const FieldSpec& spec, const FieldValue& value,
                                       const QuantizationParameters& qp, const QuantState& state,
                                       const QuantOptions& options = {});

// Building blocks, exposed for tests and BIFS-Anim.
// q == 0 -> min, q == 2^bits-1 -> max, else min + (max-min)*q/(2^bits-1), in float (Q_InverseQuantize).
float inverse_quantize(float min, float max, unsigned bits, std::uint32_t q);
// Rounded to nearest, clamped (Q_Quantize).
std::uint32_t quantize(float min, float max, unsigned bits, float value);
// ceil(log2(count+1)), computed as GPAC does (ceil(log1p(N)/log 2) in double).
unsigned coord_index_bits(std::uint32_t count);

// Unit-cube coding of normals (direction, orientation 0..2, 2 components) and rotations
// (orientation 0..3, 3 quaternion components), bits = normalNbBits in 2..31.
systems::Result<Vec3f> decode_normal(systems::BitReader& reader, unsigned bits);
systems::Result<Rotation> decode_rotation(systems::BitReader& reader, unsigned bits);
systems::Result<void> encode_normal(systems::BitWriter& writer, unsigned bits, Vec3f normal);
systems::Result<void> encode_rotation(systems::BitWriter& writer, unsigned bits, Rotation rotation);

// The useEfficientCoding SFFloat (bifs.md §5.2; GPAC gf_bifs_dec/enc_mantissa_float): keeps the
// sign, the exponent and the top 14 bits of the mantissa; 0.0 is 4 bits. NaN and ±inf are Invalid.
systems::Result<float> decode_efficient_float(systems::BitReader& reader);
systems::Result<void> encode_efficient_float(systems::BitWriter& writer, float value);
// An SFFloat component coded natively: efficient coding when the active QP asks for it,
// 32-bit IEEE otherwise (GPAC BD_ReadSFFloat; every float component of SFFloat, SFVec2f,
// SFVec3f, SFColor and SFRotation values that are not quantised).
systems::Result<float> read_sffloat(systems::BitReader& reader, const QuantizationParameters* active);
systems::Result<void> write_sffloat(systems::BitWriter& writer, float value, const QuantizationParameters* active);

}  // namespace m4f::bifs
