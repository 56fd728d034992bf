# The layers the build enforces (CMakeLists.txt, sfftrace_add_layer): for each layer, a header
# of its own compiles with its include directories, and a header of a layer it may not see does
# not (the top layer, app, sees all). Each test fails if either goes the other way.
set(layer_checks  # layer, its own header, headers it must not reach (comma-separated; - none)
  "util util/error.h scene/scene.h"
  "scene scene/scene.h sff/reader.h"
  "readers sff/reader.h geometry/shapes.h"
  "geometry geometry/shapes.h embree/embree_scene.h"
  "embree embree/embree_scene.h render/tracer.h"
  "image image/film.h texture/texture.h"
  "texture texture/texture.h render/tracer.h"
  "render render/tracer.h embree/embree_scene.h,sff/reader.h"
  "app app/cli.h -")
foreach(check IN LISTS layer_checks)
  separate_arguments(check)
  list(GET check 0 layer)
  list(GET check 1 own)
  list(GET check 2 above)
  add_test(NAME layers.${layer}
    COMMAND ${CMAKE_COMMAND} -DCOMPILER=${CMAKE_CXX_COMPILER}
            "-DINCLUDES=$<TARGET_PROPERTY:sfftrace_${layer},INCLUDE_DIRECTORIES>"
            -DOWN=${own} -DABOVE=${above} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/${layer}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/check_layer.cmake)
endforeach()
