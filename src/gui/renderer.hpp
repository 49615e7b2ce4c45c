// The 3D view's OpenGL 3.3 core renderer: one shaded mesh (height colours, two lights,
// optional wireframe) and layers of coloured points and lines. Needs a current GL 3.3
// context for its whole life. Internal to the console.
#pragma once

#include <cstdint>
#include <vector>

#include "aimpath/core/types.hpp"
#include "aimpath/gui/view_math.hpp"

namespace aimpath::gui {

/// A coloured vertex of the point and line layers (colour components 0..1).
struct ColouredVertex {
  float p[3];
  float c[3];
};

/// The layers, drawn in this order; the overlay layers (the arm's links and joints, tool
/// frames, path points, path lines, targets) are drawn without depth test so that they are
/// never hidden by the surface they lie on, the path over the arm, the path's line over its
/// (wider) points, the targets over all.
enum class Layer {
  kCloud, kSceneLines, kArm, kArmJoints, kFrames, kOverlayPoints, kOverlayLines, kTargets, kCount
};

class Renderer {
 public:
  /// Compiles the shaders. Throws ProcessingError with the GL info log when they fail.
  Renderer();
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Uploads the mesh (positions; normals area-weighted per vertex; colours by height in
  /// [z_min, z_max]). An empty mesh draws nothing.
  void set_mesh(const TriangleMesh& mesh, double z_min, double z_max);
  /// Replaces a layer's vertices: points for kCloud, kArmJoints, kOverlayPoints and kTargets,
  /// pairs of line ends for the line layers.
  void set_layer(Layer layer, const std::vector<ColouredVertex>& vertices);
  void set_point_size(Layer layer, float pixels);

  /// Draws into the viewport (x, y from the window's bottom-left, GL convention) with m.
  /// The picture is kept in an offscreen framebuffer and drawn anew only when the
  /// matrices, the size, the wireframe flag or any data changed (or after invalidate());
  /// otherwise the kept picture is copied. Returns true when it was drawn anew.
  bool draw(const ViewMatrices& m, int x, int y, int width, int height, bool wireframe);
  /// Makes the next draw() draw anew.
  void invalidate() { dirty_ = true; }

  std::size_t mesh_triangles() const { return mesh_indices_ / 3; }

 private:
  void render(const ViewMatrices& m, int width, int height, bool wireframe);

  unsigned mesh_program_ = 0, flat_program_ = 0;
  unsigned mesh_vao_ = 0, mesh_vbo_ = 0, mesh_ebo_ = 0;
  std::size_t mesh_indices_ = 0;
  unsigned layer_vao_[static_cast<int>(Layer::kCount)] = {};
  unsigned layer_vbo_[static_cast<int>(Layer::kCount)] = {};
  std::size_t layer_count_[static_cast<int>(Layer::kCount)] = {};
  unsigned fbo_ = 0, colour_rb_ = 0, depth_rb_ = 0;
  int fbo_width_ = 0, fbo_height_ = 0;
  bool dirty_ = true;
  Mat4 drawn_vp_ = Mat4::Zero();
  bool drawn_wireframe_ = false;
  float point_size_[static_cast<int>(Layer::kCount)] = {3.0f, 1.0f, 1.0f, 8.0f, 1.0f, 5.0f, 1.0f, 14.0f};
};

}  // namespace aimpath::gui
