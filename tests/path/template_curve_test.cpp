#include "aimpath/path/template_curve.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "aimpath/core/error.hpp"
#include "aimpath/path/surface_model.hpp"

namespace aimpath::path {
namespace {

using ::testing::HasSubstr;

// Rotations and the closed forms below are a few trig evaluations of O(1) values.
constexpr double kExact = 1e-12;

std::filesystem::path write_temp(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / "aimpath_template_test";
  std::filesystem::create_directories(dir);
  const auto path = dir / name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

template <typename F>
std::string input_error_message(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected InputError";
  return {};
}

TEST(TemplateSample, StepsFromZeroAndEndsExactlyAtLength) {
  const auto curve = TemplateCurve::from_expression("0.05*sin(20*x)");
  const double length = 1.234;
  const double step = 0.1;
  const auto b = sample_template(curve, length, step);
  ASSERT_EQ(b.size(), 13u);  // 0, 0.1, …, 1.1, then 1.234 (1.2 is less than half a step before it)
  for (std::size_t j = 0; j + 1 < b.size(); ++j) {
    EXPECT_DOUBLE_EQ(b[j].x(), static_cast<double>(j) * step);
    EXPECT_DOUBLE_EQ(b[j].y(), 0.05 * std::sin(20.0 * b[j].x()));
  }
  EXPECT_EQ(b.back().x(), length);
  EXPECT_DOUBLE_EQ(b.back().y(), 0.05 * std::sin(20.0 * length));
}

TEST(TemplateSample, LengthAMultipleOfStepIsNotDuplicated) {
  const auto b = sample_template(TemplateCurve::from_expression("x"), 1.0, 0.1);
  ASSERT_EQ(b.size(), 11u);
  EXPECT_EQ(b.back().x(), 1.0);
  EXPECT_LT(b[9].x(), 0.95);
}

TEST(TemplateSample, LengthAHairOverWholeStepsLeavesNoNearDuplicate) {
  // 0.60008 m at 0.01 m: the regular sample 0.60 would sit 0.08 mm before the end
  for (const double length : {0.60008, 0.60007, 0.60009, 1.0 + 1e-5, 0.3049}) {
    const double step = 0.01;
    const auto b = sample_template(TemplateCurve::from_expression("0"), length, step);
    ASSERT_GE(b.size(), 2u);
    EXPECT_EQ(b.front().x(), 0.0);
    EXPECT_EQ(b.back().x(), length);
    for (std::size_t j = 1; j < b.size(); ++j) {
      EXPECT_GE(b[j].x() - b[j - 1].x(), 0.5 * step) << "length " << length << ", sample " << j;
      EXPECT_LE(b[j].x() - b[j - 1].x(), 1.5 * step) << "length " << length << ", sample " << j;
    }
  }
}

TEST(TemplatePlan, OnAPlaneConsecutivePointsAreAtLeastHalfAStepApart) {
  const Plane plane{Vec3(0.0, 0.0, -1.0), 2.0};  // z = -2
  const std::vector<Vec3> targets{Vec3(0.0, 0.0, -2.0), Vec3(0.30008, 0.0, -2.0),
                                  Vec3(0.30008, 0.40009, -2.0)};
  TemplateOptions options;
  options.step = 0.01;
  // a straight template: each segment ends on its target
  const auto plan = plan_template(plane, targets, TemplateCurve::from_expression("0"), options);
  const auto& pts = plan.trajectory.points;
  ASSERT_GE(pts.size(), 3u);
  for (std::size_t j = 1; j < pts.size(); ++j) {
    EXPECT_GE((pts[j].p - pts[j - 1].p).norm(), 0.5 * options.step) << "point " << j;
  }
  EXPECT_LT((pts.back().p - targets.back()).norm(), 1e-9);
}

TEST(TemplateSample, StepLongerThanLengthGivesTheTwoEnds) {
  const auto b = sample_template(TemplateCurve::from_expression("2"), 0.3, 1.0);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b[0], Vec2(0.0, 2.0));
  EXPECT_EQ(b[1], Vec2(0.3, 2.0));
}

TEST(TemplateSample, PointsAreUsedAsGiven) {
  TemplateCurve curve;
  curve.points = {{0.0, 0.0}, {0.1, 0.2}, {0.05, 0.3}};  // a loop back is allowed
  EXPECT_EQ(sample_template(curve, 5.0, 0.01), curve.points);
}

TEST(TemplateSample, BadArgumentsThrowInputError) {
  EXPECT_THROW(sample_template(TemplateCurve::from_expression("x"), 1.0, 0.0), InputError);
  EXPECT_THROW(sample_template(TemplateCurve::from_expression("x"), 1.0, -0.1), InputError);
  EXPECT_THROW(sample_template(TemplateCurve::from_expression("x"), 0.0, 0.1), InputError);
  EXPECT_THROW(sample_template(TemplateCurve::from_expression("x"), 1.0, std::nan("")), InputError);
  EXPECT_THROW(sample_template(TemplateCurve::from_expression("x"), 1e3, 1e-6), InputError);  // 1e9 samples
  EXPECT_THROW(sample_template(TemplateCurve{}, 1.0, 0.1), InputError);                    // nothing given
  TemplateCurve both = TemplateCurve::from_points({{0, 0}, {1, 0}});
  both.expression = "x";
  EXPECT_THROW(sample_template(both, 1.0, 0.1), InputError);
  const auto one_point = TemplateCurve::from_points({{0, 0}});
  EXPECT_THROW(sample_template(one_point, 1.0, 0.1), InputError);
  const auto nan_point = TemplateCurve::from_points({{0, 0}, {std::nan(""), 0}});
  EXPECT_THROW(sample_template(nan_point, 1.0, 0.1), InputError);
}

TEST(TemplateExpression, MissingParenthesisNamesExpressionAndPosition) {
  const auto msg = input_error_message([] { validate_template_expression("sin(x"); });
  EXPECT_THAT(msg, HasSubstr("'sin(x'"));
  EXPECT_THAT(msg, HasSubstr("position 5"));  // the end of the expression
  EXPECT_THAT(msg, HasSubstr("parenthesis"));
}

TEST(TemplateExpression, UnknownFunctionNamesTokenAndPosition) {
  const auto msg = input_error_message([] { validate_template_expression("foo(x)"); });
  EXPECT_THAT(msg, HasSubstr("'foo(x)'"));
  EXPECT_THAT(msg, HasSubstr("position 0"));
  EXPECT_THAT(msg, HasSubstr("foo"));
}

TEST(TemplateExpression, OtherMalformedExpressions) {
  EXPECT_THAT(input_error_message([] { validate_template_expression("x*"); }),
              HasSubstr("position 2"));  // the end of the expression
  EXPECT_THAT(input_error_message([] { validate_template_expression("x+y"); }),
              HasSubstr("position 2"));  // only x is defined
  EXPECT_THROW(validate_template_expression(""), InputError);
  EXPECT_NO_THROW(validate_template_expression("0.05*sin(20*x) + x^2 - _pi"));
}

TEST(TemplateExpression, SamplingABadExpressionThrowsInputError) {
  EXPECT_THAT(input_error_message([] { sample_template(TemplateCurve::from_expression("sin(x"), 1, 0.1); }),
              HasSubstr("position"));
}

TEST(TemplateExpression, NonFiniteValueNamesTheSample) {
  // 1/(x - 0.2) is infinite at the third sample.
  const auto msg =
      input_error_message([] { sample_template(TemplateCurve::from_expression("1/(x-0.2)"), 1.0, 0.1); });
  EXPECT_THAT(msg, HasSubstr("sample 2"));
  EXPECT_THAT(msg, HasSubstr("not finite"));
  EXPECT_THROW(sample_template(TemplateCurve::from_expression("sqrt(x-0.5)"), 1.0, 0.1), InputError);
}

TEST(TemplatePointsCsv, ReadsHeaderCommentsAndSeparators) {
  const auto path = write_temp("good.csv",
                               "# a zig-zag\r\n"
                               "x,y\r\n"
                               "0,0\r\n"
                               "\r\n"
                               "0.1; -0.02\n"
                               "  0.2   0.5e-1 \n"
                               "+0.3,0\n");
  const TemplateCurve curve = read_template_points(path);
  EXPECT_TRUE(curve.expression.empty());
  EXPECT_EQ(curve.source, "good.csv");
  ASSERT_EQ(curve.points.size(), 4u);
  EXPECT_EQ(curve.points[1], Vec2(0.1, -0.02));
  EXPECT_EQ(curve.points[2], Vec2(0.2, 0.05));
  EXPECT_EQ(curve.points[3], Vec2(0.3, 0.0));
}

TEST(TemplatePointsCsv, BadRowsNameFileAndLine) {
  struct Case {
    const char* text;
    const char* expected;
  };
  const Case cases[] = {
      {"x,y\n0,0\n0.1,abc\n", ":3: y: expected a finite number, found 'abc'"},
      {"0,0\n1\n", ":2: expected 2 fields (x, y), found 1"},
      {"0,0\n1,2,3\n", ":2: expected 2 fields (x, y), found 3"},
      {"0,0\n1,\n", ":2: y: expected a finite number, found ''"},
      {"0,0\nnan,1\n", ":2: x: expected a finite number"},
      {"0,0\n1,inf\n", ":2: y: expected a finite number"},
      {"0,0\n0x1,1\n", ":2: x: expected a finite number"},
      {"x,y\n0,0\n", "at least 2 template points, found 1"},
      {"", "at least 2 template points, found 0"},
      {"0,0\nx,y\n", ":2: x: expected a finite number"},  // a header only on the first row
  };
  int i = 0;
  for (const Case& c : cases) {
    const auto path = write_temp("bad" + std::to_string(i++) + ".csv", c.text);
    const auto msg = input_error_message([&] { read_template_points(path); });
    EXPECT_THAT(msg, HasSubstr(path.string())) << c.text;
    EXPECT_THAT(msg, HasSubstr(c.expected)) << c.text;
  }
}

TEST(TemplatePointsCsv, MissingFileThrowsIoError) {
  EXPECT_THROW(read_template_points("/nonexistent/pattern.csv"), IoError);
}

TEST(TemplateRotation, MapsTemplateXToUnitA1A2AndYToHorizontalLeft) {
  const Vec3 a1s[] = {{0.5, -0.2, -1.5}, {0, 0, 0}, {-3, 4, -10}};
  const Vec3 deltas[] = {{1, 0, 0},       {0.3, 0.4, -0.2}, {-0.5, 0.1, 0.4},  // down, up
                         {0, -1, 0.01},   {-1, -1, -3},     {2, 0, 5},          // steep
                         {-0.2, 0.0, 0}};
  for (const Vec3& a1 : a1s) {
    for (const Vec3& d : deltas) {
      const Vec3 a2 = a1 + d;
      const Mat3 r = template_rotation(a1, a2);
      EXPECT_LT((r * Vec3::UnitX() - d.normalized()).norm(), kExact) << d.transpose();
      EXPECT_NEAR((r * Vec3::UnitY()).z(), 0.0, kExact);
      // ŷ to the left of travel: (x̂ × ŷ) has a positive z component.
      EXPECT_GT(d.cross(r * Vec3::UnitY()).z(), 0.0);
      EXPECT_LT((r.transpose() * r - Mat3::Identity()).norm(), kExact);
      EXPECT_NEAR(r.determinant(), 1.0, kExact);
      // Eq. 16's entries: R(2,1) = 0 and R(2,0) = −sin φ.
      EXPECT_NEAR(r(2, 1), 0.0, kExact);
    }
  }
}

TEST(TemplateRotation, LastSampleLandsAboveA2) {
  const Vec3 a1(0.4, 0.3, -1.2), a2(1.1, -0.2, -1.5);
  const double length = default_template_length(a1, a2);
  EXPECT_DOUBLE_EQ(length, (a2 - a1).norm());
  const auto b = sample_template(TemplateCurve::from_expression("0"), length, 0.07);
  const auto placed = place_template(b, a1, a2);
  EXPECT_LT((placed.front().head<2>() - a1.head<2>()).norm(), kExact);
  EXPECT_LT((placed.back().head<2>() - a2.head<2>()).norm(), kExact);
}

TEST(TemplateRotation, DegenerateTargetsThrowProcessingError) {
  const Vec3 a1(1, 2, -3);
  EXPECT_THROW(template_rotation(a1, a1), ProcessingError);
  EXPECT_THROW(template_rotation(a1, a1 + Vec3(0, 0, 0.5)), ProcessingError);
}

// Closed form of Eq. 15–16 written out by hand, independent of template_rotation.
Vec3 closed_form_placement(const Vec3& a1, const Vec3& a2, double x, double y) {
  const Vec3 d = a2 - a1;
  const double h = std::hypot(d.x(), d.y());
  const double cos_a = d.x() / h, sin_a = d.y() / h;
  const double cos_p = h / d.norm();
  return {a1.x() + x * cos_p * cos_a - y * sin_a, a1.y() + x * cos_p * sin_a + y * cos_a,
          x * d.z() / d.norm()};
}

TEST(TemplatePlane, ProjectionEqualsClosedForm) {
  Plane plane;
  plane.m = Vec3(0.2, -0.3, -1.0).normalized();
  plane.d = 1.4;
  const Vec3 a1 = project_onto_plane_along_z(plane, Vec3(0.5, 0.1, 0));
  const Vec3 a2 = project_onto_plane_along_z(plane, Vec3(1.3, -0.4, 0));
  EXPECT_NEAR(plane.signed_distance(a1), 0.0, kExact);
  const auto b = sample_template(TemplateCurve::from_expression("0.05*sin(20*x)"), (a2 - a1).norm(), 0.01);
  const auto placed = place_template(b, a1, a2);
  ASSERT_EQ(placed.size(), b.size());
  for (std::size_t j = 0; j < b.size(); ++j) {
    const Vec3 expected_xy = closed_form_placement(a1, a2, b[j].x(), b[j].y());
    EXPECT_LT((placed[j] - expected_xy).norm(), kExact) << j;
    const Vec3 t = project_onto_plane_along_z(plane, placed[j]);
    const double z = (plane.d - plane.m.x() * expected_xy.x() - plane.m.y() * expected_xy.y()) /
                     plane.m.z();
    EXPECT_LT((t - Vec3(expected_xy.x(), expected_xy.y(), z)).norm(), kExact) << j;
  }
}

TEST(TemplatePlane, VerticalPlaneThrowsProcessingError) {
  Plane wall;
  wall.m = Vec3::UnitX();
  wall.d = 2.0;
  EXPECT_THROW(project_onto_plane_along_z(wall, Vec3(0, 0, 0)), ProcessingError);
}

// A grid mesh of z = height(x, y) over [x0, x1] × [y0, y1], cells × cells quads split in
// two, wound counter-clockwise seen from +z.
template <typename Height>
TriangleMesh grid_mesh(double x0, double x1, double y0, double y1, int cells, Height height) {
  TriangleMesh mesh;
  for (int i = 0; i <= cells; ++i) {
    for (int j = 0; j <= cells; ++j) {
      const double x = x0 + (x1 - x0) * i / cells;
      const double y = y0 + (y1 - y0) * j / cells;
      mesh.vertices.emplace_back(x, y, height(x, y));
    }
  }
  const auto id = [cells](int i, int j) { return static_cast<std::uint32_t>(i * (cells + 1) + j); };
  for (int i = 0; i < cells; ++i) {
    for (int j = 0; j < cells; ++j) {
      mesh.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      mesh.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return mesh;
}

Plane tilted_plane() {
  Plane plane;
  plane.m = Vec3(0.2, -0.3, -1.0).normalized();  // below the vehicle, tilted
  plane.d = 1.4;
  return plane;
}

double plane_z(const Plane& plane, double x, double y) {
  return (plane.d - plane.m.x() * x - plane.m.y() * y) / plane.m.z();
}

// Hits on a planar mesh are barycentric combinations of exact vertices: a few ulps of O(1)
// coordinates, far below this.
constexpr double kMeshPlaneTolerance = 1e-9;

TEST(TemplatePlan, TiltedPlaneAsPlaneAndAsMeshEqualsClosedForm) {
  const Plane plane = tilted_plane();
  const MeshSurface mesh(grid_mesh(-1.0, 2.5, -1.0, 1.0, 17,
                                   [&](double x, double y) { return plane_z(plane, x, y); }));
  const Vec3 a1(0.5, 0.1, plane_z(plane, 0.5, 0.1));
  const Vec3 a2(1.3, -0.4, plane_z(plane, 1.3, -0.4));  // uphill: z rises towards A_2
  const std::vector<Vec3> targets{a1, a2};
  const auto curve = TemplateCurve::from_expression("0.05*sin(20*x)");
  TemplateOptions options;
  options.step = 0.01;
  const TemplatePlan on_plane = plan_template(plane, targets, curve, options);
  const TemplatePlan on_mesh = plan_template(mesh, targets, curve, options);
  const double length = (a2 - a1).norm();
  // 0, g, 2g, … and the end, which replaces a regular sample less than g/2 before it
  const std::size_t expected_points = static_cast<std::size_t>(std::lround(length / 0.01)) + 1;
  ASSERT_EQ(on_plane.trajectory.points.size(), expected_points);
  ASSERT_EQ(on_mesh.trajectory.points.size(), expected_points);
  EXPECT_TRUE(on_mesh.skipped.empty());
  EXPECT_EQ(on_mesh.trajectory.mode, Mode::kTemplate);
  EXPECT_EQ(on_mesh.trajectory.targets, targets);
  double s = 0.0;
  for (std::size_t j = 0; j < expected_points; ++j) {
    const double x = j + 1 == expected_points ? length : static_cast<double>(j) * 0.01;
    const Vec3 xy = closed_form_placement(a1, a2, x, 0.05 * std::sin(20.0 * x));
    const Vec3 expected(xy.x(), xy.y(), plane_z(plane, xy.x(), xy.y()));
    const auto& pp = on_plane.trajectory.points[j];
    const auto& pm = on_mesh.trajectory.points[j];
    EXPECT_LT((pp.p - expected).norm(), kExact) << j;
    EXPECT_LT((pm.p - expected).norm(), kMeshPlaneTolerance) << j;
    // a = m on the plane; on the mesh −(outward = upward) normal, the same vector.
    EXPECT_LT((pp.a - plane.m).norm(), kExact) << j;
    EXPECT_LT((pm.a - plane.m).norm(), kMeshPlaneTolerance) << j;
    EXPECT_TRUE(pm.triangle.has_value());
    EXPECT_FALSE(pp.triangle.has_value());
    EXPECT_NEAR(pm.n.dot(pm.a), 0.0, kMeshPlaneTolerance);
    EXPECT_LT((pm.o - pm.a.cross(pm.n)).norm(), kMeshPlaneTolerance);
    if (j > 0) s += (pp.p - on_plane.trajectory.points[j - 1].p).norm();
    EXPECT_NEAR(pp.s, s, kMeshPlaneTolerance);
    EXPECT_EQ(pm.segment, 0);
  }
  // n points towards the next point: for the first point, along T_2 − T_1 (a ⟂ it on a plane).
  const auto& pts = on_mesh.trajectory.points;
  EXPECT_LT((pts[0].n - (pts[1].p - pts[0].p).normalized()).norm(), kMeshPlaneTolerance);
}

TEST(TemplatePlan, DownhillTemplateEndsBesideA2) {
  const Plane plane = tilted_plane();
  const MeshSurface mesh(grid_mesh(-1.0, 2.5, -1.0, 1.0, 9,
                                   [&](double x, double y) { return plane_z(plane, x, y); }));
  const Vec3 a1(1.3, -0.4, plane_z(plane, 1.3, -0.4));
  const Vec3 a2(0.2, 0.5, plane_z(plane, 0.2, 0.5));
  ASSERT_LT(a2.z(), a1.z());
  const std::vector<Vec3> targets{a1, a2};
  TemplateOptions options;
  options.step = 0.03;
  for (const auto& plan : {plan_template(plane, targets, TemplateCurve::from_expression("x*(x-1.4)"), options),
                           plan_template(mesh, targets, TemplateCurve::from_expression("x*(x-1.4)"), options)}) {
    const auto& pts = plan.trajectory.points;
    EXPECT_LT((pts.front().p - a1).norm(), kMeshPlaneTolerance);
    // f(|A_1A_2|) ≠ 0 in general: the end lies f(L) to the left of A_2.
    const double length = (a2 - a1).norm();
    const Vec3 left = Vec3(-(a2 - a1).y(), (a2 - a1).x(), 0.0).normalized();
    const Vec3 end_xy = a2 + length * (length - 1.4) * left;
    EXPECT_LT((pts.back().p.head<2>() - end_xy.head<2>()).norm(), kMeshPlaneTolerance);
    EXPECT_NEAR(pts.back().p.z(), plane_z(plane, end_xy.x(), end_xy.y()), kMeshPlaneTolerance);
  }
}

// The upper half of a pipe of radius r, axis along x at height zc, y in [−r, r]:
// `around` facets over the half circumference, vertices on the circle.
TriangleMesh half_pipe(double x0, double x1, int along, int around, double r, double zc) {
  TriangleMesh mesh;
  for (int i = 0; i <= along; ++i) {
    for (int k = 0; k <= around; ++k) {
      const double x = x0 + (x1 - x0) * i / along;
      const double theta = std::numbers::pi * (-0.5 + static_cast<double>(k) / around);
      mesh.vertices.emplace_back(x, r * std::sin(theta), zc + r * std::cos(theta));
    }
  }
  const auto id = [around](int i, int k) { return static_cast<std::uint32_t>(i * (around + 1) + k); };
  for (int i = 0; i < along; ++i) {
    for (int k = 0; k < around; ++k) {
      mesh.faces.push_back({id(i, k), id(i + 1, k), id(i + 1, k + 1)});
      mesh.faces.push_back({id(i, k), id(i + 1, k + 1), id(i, k + 1)});
    }
  }
  return mesh;
}

TEST(TemplatePlan, SineOnAPipeWithinTheChordError) {
  const double r = 0.2, zc = -1.5;
  const int around = 32;  // facets over the half circumference: angle π/32 each
  const MeshSurface pipe(half_pipe(-0.2, 1.2, 14, around, r, zc));
  // Vertices at angle 0 lie on the crest, so the targets are exactly on the mesh.
  const std::vector<Vec3> targets{{0.0, 0.0, zc + r}, {1.0, 0.0, zc + r}};
  const double amplitude = 0.05;
  TemplateOptions options;
  options.step = 0.005;
  const TemplatePlan plan =
      plan_template(pipe, targets, TemplateCurve::from_expression("0.05*sin(20*x)"), options);
  ASSERT_EQ(plan.trajectory.points.size(), 201u);
  // The facets are chords of the circle: radially at most r(1 − cos(π/N_full)) inside it,
  // N_full = 2·around facets over the full circle. Along the vertical that is at most
  // 1/cos θ_max times more, θ_max = asin(amplitude / r) the steepest point visited.
  const double chord = r * (1.0 - std::cos(std::numbers::pi / (2 * around)));
  const double theta_max = std::asin(amplitude / r);
  const double tolerance = chord / std::cos(theta_max) + 1e-12;
  // A facet's normal is at most half a facet angle (π / (2·around)) from the radial
  // direction at any of its points, plus the angle to the point's own radius.
  const double angle_tolerance = std::numbers::pi / (2 * around) + 1e-9;
  double worst = 0.0;
  for (std::size_t j = 0; j < plan.trajectory.points.size(); ++j) {
    const auto& pt = plan.trajectory.points[j];
    const double x = std::min(0.005 * static_cast<double>(j), 1.0);
    const double y = amplitude * std::sin(20.0 * x);
    EXPECT_NEAR(pt.p.x(), x, kMeshPlaneTolerance);
    EXPECT_NEAR(pt.p.y(), y, kMeshPlaneTolerance);
    const double z_exact = zc + std::sqrt(r * r - y * y);
    EXPECT_LE(pt.p.z(), z_exact + 1e-12) << j;  // chords lie inside the circle
    EXPECT_GE(pt.p.z(), z_exact - tolerance) << j;
    worst = std::max(worst, z_exact - pt.p.z());
    const Vec3 inward = -Vec3(0.0, pt.p.y(), pt.p.z() - zc).normalized();
    EXPECT_LT(std::acos(std::clamp(pt.a.dot(inward), -1.0, 1.0)), angle_tolerance) << j;
  }
  EXPECT_GT(worst, 0.0);  // the facets are really there
}

TEST(TemplatePlan, SmoothOrientationFollowsThePipeCloser) {
  const double r = 0.2, zc = -1.5;
  const int around = 16;
  const MeshSurface pipe(half_pipe(-0.2, 1.2, 14, around, r, zc));
  const std::vector<Vec3> targets{{0.0, 0.0, zc + r}, {1.0, 0.0, zc + r}};
  TemplateOptions options;
  options.step = 0.01;
  const auto curve = TemplateCurve::from_expression("0.05*sin(20*x)");
  options.orientation = Orientation::kFace;
  const auto face = plan_template(pipe, targets, curve, options);
  options.orientation = Orientation::kSmooth;
  const auto smooth = plan_template(pipe, targets, curve, options);
  ASSERT_EQ(face.trajectory.points.size(), smooth.trajectory.points.size());
  double face_err = 0.0, smooth_err = 0.0;
  for (std::size_t j = 0; j < face.trajectory.points.size(); ++j) {
    const auto& pf = face.trajectory.points[j];
    const auto& ps = smooth.trajectory.points[j];
    EXPECT_EQ(pf.p, ps.p);
    const Vec3 inward = -Vec3(0.0, pf.p.y(), pf.p.z() - zc).normalized();
    face_err += std::acos(std::clamp(pf.a.dot(inward), -1.0, 1.0));
    smooth_err += std::acos(std::clamp(ps.a.dot(inward), -1.0, 1.0));
  }
  EXPECT_LT(smooth_err, 0.5 * face_err);
}

TEST(TemplatePlan, OffSurfaceSampleNamesItsIndexOrIsSkipped) {
  const MeshSurface strip(grid_mesh(-0.5, 1.5, -0.2, 0.2, 8, [](double, double) { return -1.0; }));
  const std::vector<Vec3> targets{{0.0, 0.0, -1.0}, {1.0, 0.0, -1.0}};
  // Samples 3 and 4 (x = 0.3, 0.4) swing 0.5 m to the left, off the 0.2 m half-width strip.
  const auto curve = TemplateCurve::from_points(
      {{0.0, 0.0}, {0.1, 0.0}, {0.2, 0.1}, {0.3, 0.5}, {0.4, 0.5}, {0.5, 0.0}, {1.0, 0.0}});
  try {
    plan_template(strip, targets, curve);
    ADD_FAILURE() << "expected ProcessingError";
  } catch (const ProcessingError& e) {
    EXPECT_THAT(e.what(), HasSubstr("template point 3"));
    EXPECT_THAT(e.what(), HasSubstr("x = 0.3"));
    EXPECT_THAT(e.what(), HasSubstr("segment 1"));
  }
  TemplateOptions options;
  options.skip_off_surface = true;
  const TemplatePlan plan = plan_template(strip, targets, curve, options);
  ASSERT_EQ(plan.skipped.size(), 2u);
  EXPECT_EQ(plan.skipped[0].index, 3u);
  EXPECT_EQ(plan.skipped[1].index, 4u);
  EXPECT_EQ(plan.skipped[1].b, Vec2(0.4, 0.5));
  ASSERT_EQ(plan.trajectory.points.size(), 5u);
  EXPECT_EQ(plan.trajectory.points[3].p, Vec3(0.5, 0.0, -1.0));
}

TEST(TemplatePlan, AllSamplesOffTheSurfaceIsAnError) {
  const MeshSurface strip(grid_mesh(-0.5, 1.5, -0.2, 0.2, 4, [](double, double) { return -1.0; }));
  TemplateOptions options;
  options.skip_off_surface = true;
  const std::vector<Vec3> targets{{0.0, 0.0, -1.0}, {1.0, 0.0, -1.0}};
  EXPECT_THROW(plan_template(strip, targets, TemplateCurve::from_expression("1"), options),
               ProcessingError);
}

TEST(TemplatePlan, SeveralTargetsRepeatTheTemplatePerSegment) {
  Plane floor;
  floor.m = -Vec3::UnitZ();
  floor.d = 2.0;
  const std::vector<Vec3> targets{{0, 0, -2}, {1, 0, -2}, {1, 1, -2}};
  TemplateOptions options;
  options.step = 0.25;
  // f(0) = f(1) = 0: the end of segment 1 is the start of segment 2, kept once.
  const auto plan =
      plan_template(floor, targets, TemplateCurve::from_expression("0.1*sin(_pi*x)"), options);
  const auto& pts = plan.trajectory.points;
  ASSERT_EQ(pts.size(), 9u);
  EXPECT_EQ(pts[3].segment, 0);
  EXPECT_LT((pts[4].p - targets[1]).norm(), kExact);
  EXPECT_EQ(pts[4].segment, 1);
  EXPECT_LT((pts.back().p - targets[2]).norm(), kExact);
  // Segment 2 heads along +y; its template's left (+y of the template) is −x.
  EXPECT_NEAR(pts[6].p.x(), 1.0 - 0.1, kExact);
}

TEST(TemplatePlan, BadInputs) {
  Plane floor;
  floor.m = -Vec3::UnitZ();
  floor.d = 2.0;
  const auto curve = TemplateCurve::from_expression("0");
  const std::vector<Vec3> one{{0, 0, -2}};
  EXPECT_THROW(plan_template(floor, one, curve), InputError);
  const std::vector<Vec3> nan{{0, 0, -2}, {std::nan(""), 0, -2}};
  EXPECT_THROW(plan_template(floor, nan, curve), InputError);
  const std::vector<Vec3> vertical{{0, 0, -2}, {0, 0, -1}};
  EXPECT_THROW(plan_template(floor, vertical, curve), ProcessingError);
  const std::vector<Vec3> good{{0, 0, -2}, {1, 0, -2}};
  EXPECT_THROW(plan_template(floor, good, TemplateCurve::from_expression("sin(x")), InputError);
  TemplateOptions options;
  options.length = -1.0;
  EXPECT_THROW(plan_template(floor, good, curve, options), InputError);
  options.length = 0.5;  // a template shorter than |A_1A_2| stops half-way
  EXPECT_LT((plan_template(floor, good, curve, options).trajectory.points.back().p -
             Vec3(0.5, 0, -2)).norm(), kExact);
}

}  // namespace
}  // namespace aimpath::path
