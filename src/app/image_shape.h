// The image's size and shape against the scene's view angles.
#pragma once

#include "app/cli.h"
#include "scene/scene.h"

namespace sfft {

// The vertical half-angle (degrees) that keeps pixels square for a horizontal one and an
// image of width x height.
double FittedHalfAngleY(double halfAngleX, int width, int height);

// Settles the image size and the scene camera's angles: the scene's own size (an NFF
// resolution) where the command line gives none, the vertical angle fitted to the image with
// --fit-aspect, and a warning where the scene's angles stretch the pixels by more than 1 %, as
// the reference draws them.
void SettleImageShape(CliOptions* cli, Scene* scene, Warnings* warnings);

}  // namespace sfft
