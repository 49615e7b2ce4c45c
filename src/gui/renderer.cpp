#include "renderer.hpp"

#define GL_GLEXT_PROTOTYPES
#include <GL/gl.h>
#include <GL/glext.h>

#include <string>

#include "aimpath/core/error.hpp"
#include "aimpath/gui/camera_view.hpp"

namespace aimpath::gui {
namespace {

const char* kMeshVertex = R"(#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec3 colour;
uniform mat4 view_projection;
out vec3 v_normal;
out vec3 v_colour;
void main() {
  v_normal = normal;
  v_colour = colour;
  gl_Position = view_projection * vec4(position, 1.0);
}
)";

const char* kMeshFragment = R"(#version 330 core
in vec3 v_normal;
in vec3 v_colour;
uniform vec3 eye_direction;
uniform int wireframe;
out vec4 frag;
void main() {
  if (wireframe != 0) { frag = vec4(0.85, 0.9, 1.0, 1.0); return; }
  vec3 n = normalize(v_normal);
  float key = abs(dot(n, normalize(vec3(0.4, 0.3, 1.0))));
  float head = abs(dot(n, eye_direction));
  frag = vec4(v_colour * (0.25 + 0.45 * key + 0.35 * head), 1.0);
}
)";

const char* kFlatVertex = R"(#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 colour;
uniform mat4 view_projection;
uniform float point_size;
out vec3 v_colour;
void main() {
  v_colour = colour;
  gl_PointSize = point_size;
  gl_Position = view_projection * vec4(position, 1.0);
}
)";

const char* kFlatFragment = R"(#version 330 core
in vec3 v_colour;
out vec4 frag;
void main() { frag = vec4(v_colour, 1.0); }
)";

unsigned compile(GLenum type, const char* source) {
  const unsigned shader = glCreateShader(type);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[1024] = {};
    glGetShaderInfoLog(shader, sizeof log, nullptr, log);
    throw ProcessingError(std::string("console: a shader does not compile: ") + log);
  }
  return shader;
}

unsigned link_program(const char* vertex, const char* fragment) {
  const unsigned vs = compile(GL_VERTEX_SHADER, vertex), fs = compile(GL_FRAGMENT_SHADER, fragment);
  const unsigned program = glCreateProgram();
  glAttachShader(program, vs);
  glAttachShader(program, fs);
  glLinkProgram(program);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[1024] = {};
    glGetProgramInfoLog(program, sizeof log, nullptr, log);
    throw ProcessingError(std::string("console: a shader program does not link: ") + log);
  }
  return program;
}

void upload_matrix(unsigned program, const Mat4& m) {
  const Eigen::Matrix4f f = m.cast<float>();  // column-major, as GL wants
  glUniformMatrix4fv(glGetUniformLocation(program, "view_projection"), 1, GL_FALSE, f.data());
}

}  // namespace

Renderer::Renderer() {
  mesh_program_ = link_program(kMeshVertex, kMeshFragment);
  flat_program_ = link_program(kFlatVertex, kFlatFragment);
  glGenVertexArrays(1, &mesh_vao_);
  glGenBuffers(1, &mesh_vbo_);
  glGenBuffers(1, &mesh_ebo_);
  glBindVertexArray(mesh_vao_);
  glBindBuffer(GL_ARRAY_BUFFER, mesh_vbo_);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, mesh_ebo_);
  for (int a = 0; a < 3; ++a) {
    glEnableVertexAttribArray(a);
    glVertexAttribPointer(a, 3, GL_FLOAT, GL_FALSE, 9 * sizeof(float),
                          reinterpret_cast<void*>(static_cast<std::uintptr_t>(3 * a * sizeof(float))));
  }
  const int n = static_cast<int>(Layer::kCount);
  glGenVertexArrays(n, layer_vao_);
  glGenBuffers(n, layer_vbo_);
  for (int l = 0; l < n; ++l) {
    glBindVertexArray(layer_vao_[l]);
    glBindBuffer(GL_ARRAY_BUFFER, layer_vbo_[l]);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(ColouredVertex), nullptr);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, sizeof(ColouredVertex),
                          reinterpret_cast<void*>(offsetof(ColouredVertex, c)));
  }
  glBindVertexArray(0);
}

Renderer::~Renderer() {
  if (fbo_) {
    glDeleteFramebuffers(1, &fbo_);
    glDeleteRenderbuffers(1, &colour_rb_);
    glDeleteRenderbuffers(1, &depth_rb_);
  }
  const int n = static_cast<int>(Layer::kCount);
  glDeleteBuffers(n, layer_vbo_);
  glDeleteVertexArrays(n, layer_vao_);
  glDeleteBuffers(1, &mesh_vbo_);
  glDeleteBuffers(1, &mesh_ebo_);
  glDeleteVertexArrays(1, &mesh_vao_);
  glDeleteProgram(mesh_program_);
  glDeleteProgram(flat_program_);
}

void Renderer::set_mesh(const TriangleMesh& mesh, double z_min, double z_max) {
  std::vector<Vec3> normals(mesh.vertices.size(), Vec3::Zero());
  for (const Face& f : mesh.faces) {
    const Vec3 n = (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]);
    for (std::uint32_t v : f) normals[v] += n;  // area-weighted
  }
  std::vector<float> data;
  data.reserve(9 * mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Vec3& p = mesh.vertices[i];
    const Vec3 n = normals[i].norm() > 0.0 ? Vec3(normals[i].normalized()) : Vec3::UnitZ();
    const Vec3f c = height_colour(p.z(), z_min, z_max);
    const float v[9] = {float(p.x()), float(p.y()), float(p.z()), float(n.x()), float(n.y()),
                        float(n.z()), c.x(), c.y(), c.z()};
    data.insert(data.end(), v, v + 9);
  }
  glBindVertexArray(mesh_vao_);
  glBindBuffer(GL_ARRAY_BUFFER, mesh_vbo_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(float)), data.data(), GL_STATIC_DRAW);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(mesh.faces.size() * sizeof(Face)),
               mesh.faces.data(), GL_STATIC_DRAW);
  glBindVertexArray(0);
  mesh_indices_ = 3 * mesh.faces.size();
  dirty_ = true;
}

void Renderer::set_layer(Layer layer, const std::vector<ColouredVertex>& vertices) {
  const int l = static_cast<int>(layer);
  glBindBuffer(GL_ARRAY_BUFFER, layer_vbo_[l]);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(ColouredVertex)),
               vertices.data(), GL_DYNAMIC_DRAW);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  layer_count_[l] = vertices.size();
  dirty_ = true;
}

void Renderer::set_point_size(Layer layer, float pixels) {
  if (point_size_[static_cast<int>(layer)] != pixels) dirty_ = true;
  point_size_[static_cast<int>(layer)] = pixels;
}

bool Renderer::draw(const ViewMatrices& m, int x, int y, int width, int height, bool wireframe) {
  if (!fbo_ || width != fbo_width_ || height != fbo_height_) {
    if (!fbo_) {
      glGenFramebuffers(1, &fbo_);
      glGenRenderbuffers(1, &colour_rb_);
      glGenRenderbuffers(1, &depth_rb_);
    }
    glBindRenderbuffer(GL_RENDERBUFFER, colour_rb_);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
    glBindRenderbuffer(GL_RENDERBUFFER, depth_rb_);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
    glBindRenderbuffer(GL_RENDERBUFFER, 0);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, colour_rb_);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_rb_);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw ProcessingError("console: the 3D view's offscreen framebuffer is incomplete");
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    fbo_width_ = width;
    fbo_height_ = height;
    dirty_ = true;
  }
  const Mat4 vp = m.projection * m.view;
  const bool redraw = dirty_ || vp != drawn_vp_ || wireframe != drawn_wireframe_;
  if (redraw) {
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    render(m, width, height, wireframe);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    dirty_ = false;
    drawn_vp_ = vp;
    drawn_wireframe_ = wireframe;
  }
  glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  glBlitFramebuffer(0, 0, width, height, x, y, x + width, y + height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  return redraw;
}

void Renderer::render(const ViewMatrices& m, int width, int height, bool wireframe) {
  glViewport(0, 0, width, height);
  glClearColor(kWaterRgb[0] / 255.0f, kWaterRgb[1] / 255.0f, kWaterRgb[2] / 255.0f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  glDisable(GL_CULL_FACE);
  glEnable(GL_PROGRAM_POINT_SIZE);
  const Mat4 vp = m.projection * m.view;

  if (mesh_indices_ > 0) {
    glUseProgram(mesh_program_);
    upload_matrix(mesh_program_, vp);
    const Eigen::Vector3f eye = m.view.block<1, 3>(2, 0).transpose().cast<float>();  // towards the eye
    glUniform3f(glGetUniformLocation(mesh_program_, "eye_direction"), eye.x(), eye.y(), eye.z());
    glUniform1i(glGetUniformLocation(mesh_program_, "wireframe"), wireframe ? 1 : 0);
    glPolygonMode(GL_FRONT_AND_BACK, wireframe ? GL_LINE : GL_FILL);
    glBindVertexArray(mesh_vao_);
    glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(mesh_indices_), GL_UNSIGNED_INT, nullptr);
    glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
  }

  glUseProgram(flat_program_);
  upload_matrix(flat_program_, vp);
  const GLint size = glGetUniformLocation(flat_program_, "point_size");
  for (int l = 0; l < static_cast<int>(Layer::kCount); ++l) {
    if (layer_count_[l] == 0) continue;
    const Layer layer = static_cast<Layer>(l);
    const bool overlay = layer != Layer::kCloud && layer != Layer::kSceneLines;
    if (overlay) glDisable(GL_DEPTH_TEST);
    else glEnable(GL_DEPTH_TEST);
    glUniform1f(size, point_size_[l]);
    glBindVertexArray(layer_vao_[l]);
    const bool lines = layer == Layer::kSceneLines || layer == Layer::kArm || layer == Layer::kFrames ||
                       layer == Layer::kOverlayLines;
    glLineWidth(layer == Layer::kArm ? 4.0f : lines && overlay ? 2.0f : 1.0f);
    glDrawArrays(lines ? GL_LINES : GL_POINTS, 0, static_cast<GLsizei>(layer_count_[l]));
  }
  glLineWidth(1.0f);
  glBindVertexArray(0);
  glUseProgram(0);
  glDisable(GL_DEPTH_TEST);
}

}  // namespace aimpath::gui
