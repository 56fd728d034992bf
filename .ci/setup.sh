#!/usr/bin/env bash
# One-step set-up on Debian 12.
#   .ci/setup.sh demo   install what is missing, build, render scenes/logo.sff to out/logo.png
#   .ci/setup.sh test   install what is missing, build, run the whole CTest suite, then again
#                       under ASan and UBSan, the multi-threaded tests under TSan, then a
#                       short libFuzzer run of the scene readers
set -euo pipefail
cd "$(dirname "$0")/.."
mode="${1:-demo}"

packages=(cmake ninja-build g++ cpp pkg-config python3 libembree-dev libopenimageio-dev
          openimageio-tools libglm-dev libosd-dev libtbb-dev libpng-dev libgtest-dev
          libbenchmark-dev nlohmann-json3-dev)
# The fuzz targets need clang and its libFuzzer runtime; the package tests dpkg-shlibdeps (for
# cpack's DEB), groff (the man page), a real browser (the HTML report), and the farm tests a
# throw-away Slurm cluster (tests/farm/slurm_cluster.py starts and stops it).
if [ "$mode" = test ]; then packages+=(clang libclang-rt-14-dev dpkg-dev groff-base chromium slurm-wlm munge
                                parallel); fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  echo "installing: ${missing[*]}"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build --parallel "$(nproc)"

case "$mode" in
  demo)
    mkdir -p out
    ./build/sfftrace --size 512x512 --stats scenes/logo.sff -o out/logo.png
    echo "wrote out/logo.png"
    ;;
  test)
    (cd build && ctest --output-on-failure --parallel "$(nproc)")
    # The same suite under AddressSanitizer and UndefinedBehaviorSanitizer (the reference
    # picture comparisons aside: they only repeat the renders above, slowly; so does the Debian
    # package of the instrumented build; cli.tiles and cli.diff in their short form,
    # SFFTRACE_TEST_QUICK). GCC 12's
    # -Wmaybe-uninitialized misfires inside libstdc++'s <regex> under the sanitizers.
    cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DSFFTRACE_BUILD_BENCHMARKS=OFF \
      -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined -Wno-maybe-uninitialized" \
      -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined"
    cmake --build build-asan --parallel "$(nproc)"
    # GCC 12's LeakSanitizer misreads glibc 2.36's dynamic TLS once dlopen resizes the DTV (the
    # OpenImageIO module's libraries): its tracer then dies at exit ("Tracer caught signal 11",
    # exit 1). Without intercepting __tls_get_addr it skips those blocks and still finds leaks.
    (cd build-asan && ASAN_OPTIONS=intercept_tls_get_addr=0 SFFTRACE_TEST_QUICK=1 \
       ctest --output-on-failure --parallel "$(nproc)" -E "^ref\.|^package\.deb$")
    # The tests whose renders use more than one thread, under ThreadSanitizer (clang): a report
    # fails its test, and the canaries (tsan.*) pass only when their race is reported
    # (docs/robustness.md, "ThreadSanitizer").
    cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang \
      -DCMAKE_CXX_COMPILER=clang++ -DSFFTRACE_BUILD_BENCHMARKS=OFF -DSFFTRACE_TSAN=ON
    cmake --build build-tsan --parallel "$(nproc)" --target sfftrace sfftrace_tests sfftrace_tsan_canary
    tsan_tests='^(Render|EmbreeScene|EyeCoverage|Robustness|NffSpd)\.|^(cli\.(movie|launcher)|golden\.bundled'
    tsan_tests+='|stress\.(total_internal_reflection|far_\+90000|surface_acne|tiny_sphere_coverage)'
    tsan_tests+='|extremes\.(ray_tree_256|sigint_[a-z_]+|sigterm_pic|sighup_movie_frames|big_scn_spheres_100000'
    tsan_tests+='|big_csg_wide_10000)|ref\.main\.demo_256_p3|ref\.features\.feat_(tex18_imagemap|opt_ambient)'
    tsan_tests+='|ref\.scn\.scn_text3d|ref\.mask_and_raw|tsan\.canary_(tbb|embree))$'
    (export TSAN_OPTIONS="halt_on_error=1 suppressions=$PWD/tests/tsan/suppressions.txt"
     cd build-tsan && ctest --output-on-failure --parallel "$(nproc)" -R "$tsan_tests" -E TooLargeAnImage)
    # libFuzzer on the SFF, NFF and SCN readers and the scene builder, and on rendering SFF
    # (with ASan and UBSan), 25 s per target: a crash, a sanitizer report, a non-finite pixel or
    # a hang fails CI.
    cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DCMAKE_CXX_COMPILER=clang++ -DSFFTRACE_BUILD_FUZZERS=ON -DSFFTRACE_BUILD_TESTS=OFF \
      -DSFFTRACE_BUILD_BENCHMARKS=OFF
    cmake --build build-fuzz --parallel "$(nproc)" --target sfftrace_fuzzers
    python3 tests/fuzz/run_fuzzers.py --build build-fuzz --seconds 25
    ;;
  *)
    echo "usage: .ci/setup.sh demo|test" >&2
    exit 2
    ;;
esac
