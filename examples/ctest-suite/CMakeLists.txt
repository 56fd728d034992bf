# An image-test suite in a CMake project of its own, as a user of sfftrace writes one: each test
# renders a scene and compares the picture with its reference (see README.md).
cmake_minimum_required(VERSION 3.21)
project(sfftrace_example_suite NONE)
enable_testing()

find_package(sfftrace 0.1 REQUIRED)

# The default thresholds: a pixel fails when a channel differs by more than 0.02, the test
# when more than 0.5 % of the pixels fail.
sfftrace_add_image_test(NAME spheres
  SCENE scenes/spheres.sff REFERENCE references/spheres.png
  OPTIONS --size 160x120 --fit-aspect)

# rtrace's own option words, and its PIC format: the picture is rendered as a PIC too.
sfftrace_add_image_test(NAME lamp
  SCENE scenes/lamp.sff REFERENCE references/lamp.pic
  OPTIONS w128 h128 LABELS rtrace)

# Jittered samples differ from seed to seed pixel by pixel; compared after a 5 x 5 box blur
# they match the reference rendered with another seed.
sfftrace_add_image_test(NAME spheres_jitter
  SCENE scenes/spheres.sff REFERENCE references/spheres_jitter.png
  OPTIONS --size 160x120 --fit-aspect --samples 1 --jitter --seed 2
  BLUR 2 LABELS noisy TIMEOUT 60)

# Either picture is right (say, one per shading model a build may default to): the test passes
# when one matches and says which one did.
sfftrace_add_image_test(NAME spheres_either_model
  SCENE scenes/spheres.sff REFERENCE references/spheres_phong.png
  ALTERNATES references/spheres.png
  OPTIONS --size 160x120 --fit-aspect)
