// A Mesh and a texture image held by the GL context: vertex arrays and buffers built once, drawn
// every frame, released through the same GlApi.
#pragma once

#include <cstdint>

#include "compositor/backend/gl_api.hpp"
#include "compositor/render/image_loader.hpp"
#include "compositor/render/mesh.hpp"

namespace m4f::compositor {

class GpuMesh {
 public:
  GpuMesh(const GlApi& gl, const Mesh& mesh);
  ~GpuMesh();
  GpuMesh(const GpuMesh&) = delete;
  GpuMesh& operator=(const GpuMesh&) = delete;

  // Rewrites the vertex attributes in place from `mesh`, whose indices are those of the mesh
  // this was made from; false (nothing written) when its vertex count or attributes differ.
  bool update_vertices(const Mesh& mesh);

  // Draws the mesh's primitives, or its outline (2-D shapes: line pairs), with the current program.
  void draw() const;
  void draw_outline() const;
  bool has_outline() const { return outline_count_ != 0; }
  // Attributes the mesh lacks are given constant values before drawing (glVertexAttrib4f).
  bool has_normals() const { return has_normals_; }
  bool has_colors() const { return has_colors_; }
  bool has_texcoords() const { return has_texcoords_; }
  bool solid() const { return solid_; }
  std::uint64_t triangle_count() const { return primitive_ == Primitive::Triangles ? index_count_ / 3 : 0; }

 private:
  const GlApi& gl_;
  GLuint vertex_array_ = 0;
  GLuint buffers_[5] = {};  // positions, normals, colors, texcoords, indices (+ outline below)
  GLuint outline_buffer_ = 0;
  GLuint outline_array_ = 0;
  GLsizei vertex_count_ = 0;
  GLsizei index_count_ = 0;
  GLsizei outline_count_ = 0;
  Primitive primitive_ = Primitive::Triangles;
  bool has_normals_ = false;
  bool has_colors_ = false;
  bool has_texcoords_ = false;
  bool solid_ = true;
};

struct TextureSampling {
  bool repeat_s = true;
  bool repeat_t = true;
};

class GpuTexture {
 public:
  GpuTexture(const GlApi& gl, const RgbaImage& image, TextureSampling sampling);
  ~GpuTexture();
  GpuTexture(const GpuTexture&) = delete;
  GpuTexture& operator=(const GpuTexture&) = delete;

  void bind(GLenum unit) const;
  std::uint8_t components() const { return components_; }
  std::uint32_t width() const { return width_; }
  std::uint32_t height() const { return height_; }

 private:
  const GlApi& gl_;
  GLuint name_ = 0;
  std::uint8_t components_ = 4;
  std::uint32_t width_ = 0;
  std::uint32_t height_ = 0;
};

}  // namespace m4f::compositor
