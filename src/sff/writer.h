// The SFF writer: a scene description written back as SFF that the reference rtrace reads and
// renders to the same picture (sff.md §7-§13), and that the reader reads back to the same Scene.
#pragma once

#include <ostream>
#include <string>

#include "scene/scene.h"

namespace sfft {

// Writes `scene` as one self-contained SFF file:
// - every number in the shortest form that reads back to the same double;
// - polygon, patch and triangle data and text commands inline (`-`); colour maps, image maps,
//   fonts and encodings by absolute file name, since rtrace looks names up in its working
//   directory;
// - transformations (one composed record 65) and textures (records 64) right after their
//   object, so rtrace needs `t1` for the textures (see writer.cpp for why not `t2`);
// - the title line lists the rtrace words the file needs (t1, +S, +L).
// Throws InputError naming the object, light or surface that the reference cannot read as it
// is (a number outside the reference's range, a list inside a list, a quote in a text string).
void WriteSff(const Scene& scene, std::ostream& out);

// Writes the file through a temporary file beside `path` that is renamed over it, so a failed
// write leaves no partial scene; "-" writes to standard output. Throws InputError on failure.
void WriteSffFile(const Scene& scene, const std::string& path);

}  // namespace sfft
