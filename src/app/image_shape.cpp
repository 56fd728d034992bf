#include "app/image_shape.h"

#include <cmath>

namespace sfft {

double FittedHalfAngleY(double halfAngleX, int width, int height) {
    return std::atan(std::tan(halfAngleX * M_PI / 180.0) * height / width) * 180.0 / M_PI;
}

void SettleImageShape(CliOptions* cli, Scene* scene, Warnings* warnings) {
    RenderOptions& r = cli->render;
    if (const auto& asked = scene->imageSize) {
        const std::string size = std::to_string(asked->width) + "x" + std::to_string(asked->height);
        if (cli->sizeGiven) {
            if (asked->width != r.width || asked->height != r.height)
                warnings->Add(asked->loc, "the scene asks for a " + size +
                                              " image; the command line's " +
                                              std::to_string(r.width) + "x" +
                                              std::to_string(r.height) + " is rendered");
        } else if (asked->width < 16 || asked->height < 16 || asked->width > 65535 ||
                   asked->height > 65535) {
            warnings->Add(asked->loc, "the scene's resolution " + size +
                                          " lies outside 16..65535 a side: not used");
        } else {
            r.width = asked->width;
            r.height = asked->height;
        }
    }
    Camera& camera = scene->camera;
    if (cli->fitAspect) {
        camera.halfAngleY = FittedHalfAngleY(camera.halfAngleX, r.width, r.height);
        return;
    }
    const double stretch = (std::tan(camera.halfAngleX * M_PI / 180.0) / r.width) /
                           (std::tan(camera.halfAngleY * M_PI / 180.0) / r.height);
    if (std::abs(stretch - 1.0) > 0.01 && !cli->movie.Active())
        warnings->Add(camera.anglesLoc,
                      "the view angles and the " + std::to_string(r.width) + "x" +
                          std::to_string(r.height) + " image make pixels " +
                          std::to_string(static_cast<int>(std::lround(stretch * 100))) +
                          " % as wide as tall (as rtrace draws them); --fit-aspect "
                          "keeps them square");
}

}  // namespace sfft
