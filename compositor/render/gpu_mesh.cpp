#include "compositor/render/gpu_mesh.hpp"

#include <vector>

namespace m4f::compositor {
namespace {

// Attribute locations shared with the shaders (scene_shaders.cpp).
enum Attribute : GLuint { kPosition = 0, kNormal = 1, kColor = 2, kTexcoord = 3 };

template <class T>
void upload_attribute(const GlApi& gl, GLuint buffer, GLuint location, const std::vector<T>& values, GLint components) {
  gl.BindBuffer(GL_ARRAY_BUFFER, buffer);
  gl.BufferData(GL_ARRAY_BUFFER, GLsizeiptr(values.size() * sizeof(T)), values.data(), GL_STATIC_DRAW);
  gl.VertexAttribPointer(location, components, GL_FLOAT, GL_FALSE, 0, nullptr);
  gl.EnableVertexAttribArray(location);
}

template <class T>
void replace_attribute(const GlApi& gl, GLuint buffer, const std::vector<T>& values) {
  gl.BindBuffer(GL_ARRAY_BUFFER, buffer);
  gl.BufferSubData(GL_ARRAY_BUFFER, 0, GLsizeiptr(values.size() * sizeof(T)), values.data());
}

GLenum gl_primitive(Primitive primitive) {
  switch (primitive) {
    case Primitive::Lines: return GL_LINES;
    case Primitive::Points: return GL_POINTS;
    case Primitive::Triangles: break;
  }
  return GL_TRIANGLES;
}

}  // namespace

GpuMesh::GpuMesh(const GlApi& gl, const Mesh& mesh) : gl_(gl), primitive_(mesh.primitive), solid_(mesh.solid) {
  gl_.GenVertexArrays(1, &vertex_array_);
  gl_.GenBuffers(5, buffers_);
  gl_.BindVertexArray(vertex_array_);
  upload_attribute(gl_, buffers_[0], kPosition, mesh.positions, 3);
  vertex_count_ = GLsizei(mesh.positions.size());
  has_normals_ = !mesh.normals.empty();
  has_colors_ = !mesh.colors.empty();
  has_texcoords_ = !mesh.texcoords.empty();
  if (has_normals_) upload_attribute(gl_, buffers_[1], kNormal, mesh.normals, 3);
  if (has_colors_) upload_attribute(gl_, buffers_[2], kColor, mesh.colors, 4);
  if (has_texcoords_) upload_attribute(gl_, buffers_[3], kTexcoord, mesh.texcoords, 2);
  gl_.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, buffers_[4]);
  gl_.BufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(mesh.indices.size() * sizeof(std::uint32_t)), mesh.indices.data(),
                 GL_STATIC_DRAW);
  index_count_ = GLsizei(mesh.indices.size());
  if (!mesh.outline_indices.empty()) {
    // A second vertex array over the same positions: element buffers belong to vertex arrays.
    gl_.GenVertexArrays(1, &outline_array_);
    gl_.GenBuffers(1, &outline_buffer_);
    gl_.BindVertexArray(outline_array_);
    gl_.BindBuffer(GL_ARRAY_BUFFER, buffers_[0]);
    gl_.VertexAttribPointer(kPosition, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
    gl_.EnableVertexAttribArray(kPosition);
    if (has_colors_) {
      gl_.BindBuffer(GL_ARRAY_BUFFER, buffers_[2]);
      gl_.VertexAttribPointer(kColor, 4, GL_FLOAT, GL_FALSE, 0, nullptr);
      gl_.EnableVertexAttribArray(kColor);
    }
    gl_.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, outline_buffer_);
    gl_.BufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(mesh.outline_indices.size() * sizeof(std::uint32_t)),
                   mesh.outline_indices.data(), GL_STATIC_DRAW);
    outline_count_ = GLsizei(mesh.outline_indices.size());
  }
  gl_.BindVertexArray(0);
}

GpuMesh::~GpuMesh() {
  gl_.DeleteBuffers(5, buffers_);
  gl_.DeleteVertexArrays(1, &vertex_array_);
  if (outline_array_ != 0) {
    gl_.DeleteBuffers(1, &outline_buffer_);
    gl_.DeleteVertexArrays(1, &outline_array_);
  }
}

bool GpuMesh::update_vertices(const Mesh& mesh) {
  if (GLsizei(mesh.positions.size()) != vertex_count_ || mesh.normals.empty() == has_normals_ ||
      mesh.colors.empty() == has_colors_ || mesh.texcoords.empty() == has_texcoords_)
    return false;
  replace_attribute(gl_, buffers_[0], mesh.positions);
  if (has_normals_) replace_attribute(gl_, buffers_[1], mesh.normals);
  if (has_colors_) replace_attribute(gl_, buffers_[2], mesh.colors);
  if (has_texcoords_) replace_attribute(gl_, buffers_[3], mesh.texcoords);
  gl_.BindBuffer(GL_ARRAY_BUFFER, 0);
  return true;
}

void GpuMesh::draw() const {
  if (index_count_ == 0) return;
  gl_.BindVertexArray(vertex_array_);
  gl_.DrawElements(gl_primitive(primitive_), index_count_, GL_UNSIGNED_INT, nullptr);
}

void GpuMesh::draw_outline() const {
  if (outline_count_ == 0) return;
  gl_.BindVertexArray(outline_array_);
  gl_.DrawElements(GL_LINES, outline_count_, GL_UNSIGNED_INT, nullptr);
}

GpuTexture::GpuTexture(const GlApi& gl, const RgbaImage& image, TextureSampling sampling)
    : gl_(gl), components_(image.components), width_(image.width), height_(image.height) {
  gl_.GenTextures(1, &name_);
  gl_.BindTexture(GL_TEXTURE_2D, name_);
  gl_.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  // Texture coordinate t = 0 is the bottom of the picture (VRML97 §4.6.11), so rows go in bottom-up.
  std::vector<std::uint8_t> flipped(image.pixels.size());
  const std::size_t row = std::size_t(image.width) * 4;
  for (std::uint32_t y = 0; y < image.height; ++y)
    std::copy_n(image.pixels.begin() + std::ptrdiff_t(y * row), row,
                flipped.begin() + std::ptrdiff_t((image.height - 1 - y) * row));
  gl_.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, GLsizei(image.width), GLsizei(image.height), 0, GL_RGBA, GL_UNSIGNED_BYTE,
                 flipped.data());
  gl_.GenerateMipmap(GL_TEXTURE_2D);
  gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, sampling.repeat_s ? GL_REPEAT : GL_CLAMP_TO_EDGE);
  gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, sampling.repeat_t ? GL_REPEAT : GL_CLAMP_TO_EDGE);
}

GpuTexture::~GpuTexture() { gl_.DeleteTextures(1, &name_); }

void GpuTexture::bind(GLenum unit) const {
  gl_.ActiveTexture(unit);
  gl_.BindTexture(GL_TEXTURE_2D, name_);
}

}  // namespace m4f::compositor
