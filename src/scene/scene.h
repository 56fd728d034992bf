// The plain scene description: what an SFF, SCN or NFF file says (SCN and NFF as their SFF
// translation would), with the source location of every record. No Embree, no rendering state;
// the builder turns it into geometry. src/scene/sff_schema.h has the records' layouts.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "util/error.h"
#include "util/heap_optional.h"
#include "util/transform.h"

namespace sfft {

using Rgb = glm::dvec3;

struct Camera {
    Vec3 eye{0.0}, look{0.0, 0.0, 1.0}, up{0.0, 1.0, 0.0};
    double halfAngleX = 30.0, halfAngleY = 30.0;  // degrees, centre to edge
    FileLoc loc;                                  // the view's first line (the eye)
    FileLoc anglesLoc;                            // where the view angles are given
};

// What the reference refuses in a view (sff.md §8): the eye on the look point, a zero up vector,
// or one within 5 degrees of the view direction, which leaves the image plane's axes undefined.
enum class ViewFault { None, EyeAtLook, NoUp, UpAlongGaze };
ViewFault FindViewFault(const Vec3& eye, const Vec3& look, const Vec3& up);
// The last test alone, on unit vectors.
bool UpAlongGaze(const Vec3& unitGaze, const Vec3& unitUp);
// Throws a reader's InputError for a fault of `camera`'s view: at camera.loc for the eye, at
// `upLoc` for the up vector.
void CheckView(const Camera& camera, const FileLoc& upLoc);

enum class LightType { Point = 1, Spot = 2, Extended = 3, Planar = 4 };

struct Light {
    LightType type = LightType::Point;
    Vec3 position{0.0};
    Rgb brightness{1.0};  // absolute values
    std::array<bool, 3> attenuated{true, true,
                                   true};  // false where the file gave a negative channel
    // Spot (type 2): the direction it shines along, cone half-angle and fall-off factor.
    Vec3 direction{0.0, 0.0, 1.0};
    double angle = 180.0, factor = 1.0;
    // Extended (type 3): sphere radius and sample count.
    double radius = 0.0;
    int samples = 1;
    // Planar or linear (type 4): edge vectors and samples along each.
    Vec3 vector1{0.0}, vector2{0.0};
    int samples1 = 1, samples2 = 0;
    FileLoc loc;
};

// A surface as the reference keeps it after reading (sff.md §10), plus the numbers as written.
// What shading reads of a surface (and textures change per point): plain values, cheap to
// copy for every shading point.
struct SurfaceShading {
    int type = 1;
    Rgb color{1.0};
    bool emitter = false, noshadow = false;
    Rgb diffuse{0.0}, specular{0.0}, transparent{0.0};
    Rgb metalness{0.0}, diffuseFactor{1.0};
    double phong = 3.0;
};

struct Surface : SurfaceShading {
    std::vector<double> written;  // the record's numbers after the type, as read
    FileLoc loc;
};

enum class ObjectKind {
    Sphere = 1,
    Box = 2,
    Patch = 3,
    Cone = 4,
    Polygon = 5,
    Triangle = 6,
    Text = 7,
    Csg = 66,
    List = 67
};

const char* ObjectKindName(ObjectKind kind);

struct SphereShape {
    Vec3 center{0.0};
    double radius = 1.0;
};

struct BoxShape {
    Vec3 center{0.0}, halfSize{1.0};
};

struct ConeShape {
    Vec3 base{0.0};
    double baseRadius = 1.0;
    Vec3 apex{0.0, 0.0, 1.0};
    double apexRadius = 1.0;
};

// A block of polygons sharing one vertex pool (already scaled and offset).
struct PolygonBlock {
    std::vector<Vec3> vertices;
    std::vector<std::vector<int>> polygons;  // 0-based indices into vertices
    std::vector<FileLoc> polygonLocs;
};

struct TriangleRecord {
    std::array<Vec3, 3> position;
    std::array<Vec3, 3> normal;    // as written (not normalised)
    std::array<int, 3> surface{};  // 0-based; only with per-vertex surfaces
    FileLoc loc;
};

struct TriangleBlock {
    bool perVertexSurfaces = false;  // surface index 0 on the record
    std::vector<TriangleRecord> triangles;
};

// Patches: 12 boundary points each (sff.md §12), indices into a shared pool.
struct PatchBlock {
    std::vector<Vec3> vertices;
    std::vector<std::array<int, 12>> patches;  // 0-based
    std::vector<FileLoc> patchLocs;
};

// One command of a text3d command file.
struct TextCommand {
    enum class Kind { Spacing, Orientation, Scale, Font, Encoding, At } kind;
    std::vector<double> numbers;
    std::string text;  // file name for Font/Encoding, the string for At
    FileLoc loc;
};

struct TextShape {
    std::string commandFile;  // "-" when inline
    std::vector<TextCommand> commands;
};

enum class CsgOp { Union = 0, Difference = 1, Intersection = 2 };

// Members are indices into Scene::objects.
struct CsgShape {
    CsgOp op = CsgOp::Union;
    std::vector<int> left, right;
};

struct ListShape {
    std::vector<int> members;
};

using Shape = std::variant<SphereShape, BoxShape, ConeShape, PolygonBlock, TriangleBlock,
                           PatchBlock, TextShape, CsgShape, ListShape>;

// One scene object: what the format numbers 1, 2, 3, ... for texture and transformation
// references. Scene::objects[n - 1] is scene object n.
struct Object {
    ObjectKind kind = ObjectKind::Sphere;
    int surface = 0;          // 0-based; -1 means inherit (CSG, list) or per vertex (triangles)
    double refraction = 1.0;  // < 1 on CSG and lists means inherit
    Shape shape;
    HeapOptional<Mat4> transform;  // composed transformation records (65), object to world
    std::vector<FileLoc> transformLocs;
    std::vector<int> textures;  // indices into Scene::textures, in application order
    int parent = -1;            // enclosing CSG or list, or -1 at top level
    FileLoc loc;
};

// Colour map: 256 RGB entries scaled to 0..1.
struct ColorMap {
    std::string file;
    std::vector<Rgb> entries;
};

enum class TextureType {
    Null = 0,
    Checker,
    Blotch,
    Bump,
    Marble,
    Fbm,
    FbmBump,
    Wood,
    Round,
    Bozo,
    Ripples,
    Waves,
    Spotted,
    Dents,
    Agate,
    Wrinkles,
    Granite,
    Gradient,
    ImageMap,
    Gloss,
    Bump3
};

const char* TextureTypeName(TextureType type);

struct Texture {
    TextureType type = TextureType::Null;
    int object = 0;              // index into Scene::objects
    std::optional<Mat4> matrix;  // texture space to world; absent when all zero
    std::vector<double> params;  // the type's numbers in file order
    int surface = -1;            // checker, blotch: 0-based surface index
    std::optional<ColorMap> colorMap;
    std::string imageFile;      // image map
    bool inlineRecord = false;  // record 64 in the objects section
    FileLoc loc;
};

// CSG trees and lists nest at most this deep: the reference's own default (+C 256). Building
// and intersecting a group recurse once per level, and this depth stays inside a thread's
// stack also under the sanitizers (docs/robustness.md).
constexpr int kMaxGroupNesting = 256;

// The image size a scene asks for (NFF's resolution line), used where the command line gives
// none.
struct ImageSize {
    int width = 0, height = 0;
    FileLoc loc;
};

struct Scene {
    std::string file;
    Camera camera;
    Rgb background{0.0}, ambient{0.0};
    std::vector<Light> lights;
    std::vector<Surface> surfaces;
    std::vector<Object> objects;
    std::vector<int> roots;  // top-level objects
    std::vector<Texture> textures;
    std::optional<ImageSize> imageSize;
};

}  // namespace sfft
