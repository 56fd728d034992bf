#include "app/image_shape.h"

#include <gtest/gtest.h>

#include <cmath>

namespace sfft {
namespace {

CliOptions Options(std::vector<std::string> args) {
    args.insert(args.end(), {"s.sff", "-o", "o.png"});
    return ParseCommandLine(args);
}

Scene SquareView() {
    Scene scene;
    scene.camera.halfAngleX = scene.camera.halfAngleY = 30.0;
    scene.camera.loc = FileLoc{"s.sff", 2};
    scene.camera.anglesLoc = FileLoc{"s.sff", 5};  // the warning points at the angles
    return scene;
}

TEST(ImageShape, FitAspectKeepsPixelsSquare) {
    CliOptions cli = Options({"--size", "800x600", "--fit-aspect"});
    Scene scene = SquareView();
    Warnings warnings;
    SettleImageShape(&cli, &scene, &warnings);
    EXPECT_DOUBLE_EQ(scene.camera.halfAngleX, 30.0);
    EXPECT_NEAR(std::tan(scene.camera.halfAngleY * M_PI / 180.0),
                std::tan(30.0 * M_PI / 180.0) * 600.0 / 800.0, 1e-15);
    EXPECT_TRUE(warnings.All().empty());
}

TEST(ImageShape, StretchedPixelsAreSaid) {
    CliOptions cli = Options({"--size", "800x600"});
    Scene scene = SquareView();
    Warnings warnings;
    SettleImageShape(&cli, &scene, &warnings);
    EXPECT_DOUBLE_EQ(scene.camera.halfAngleY, 30.0);  // as rtrace draws it
    EXPECT_EQ(warnings.All(),
              std::vector<std::string>{"s.sff:5: warning: the view angles and the 800x600 image "
                                       "make pixels 75 % as wide as tall (as rtrace draws them); "
                                       "--fit-aspect keeps them square"});
    CliOptions square = Options({"--size", "600x600"});
    Warnings none;
    SettleImageShape(&square, &scene, &none);
    EXPECT_TRUE(none.All().empty());
}

TEST(ImageShape, SceneResolutionIsTheDefaultSize) {
    Scene scene = SquareView();
    scene.imageSize = ImageSize{320, 320, FileLoc{"s.nff", 7}};
    CliOptions cli = Options({});
    Warnings warnings;
    SettleImageShape(&cli, &scene, &warnings);
    EXPECT_EQ(cli.render.width, 320);
    EXPECT_EQ(cli.render.height, 320);
    EXPECT_TRUE(warnings.All().empty());
    CliOptions given = Options({"w64"});
    SettleImageShape(&given, &scene, &warnings);
    EXPECT_EQ(given.render.width, 64);
    EXPECT_EQ(warnings.All(),
              std::vector<std::string>{"s.nff:7: warning: the scene asks for a 320x320 image; "
                                       "the command line's 64x64 is rendered"});
}

}  // namespace
}  // namespace sfft
