#!/usr/bin/env bash
# Installs every Debian package confmap's build, tests and benchmarks need, and the browser
# viewer's npm packages (confmap/viz/web, pinned by its package-lock.json).
# Idempotent: packages already present are left as they are.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev
  libopencv-dev opencv-doc
  libyaml-cpp-dev
  libcli11-dev
  libspdlog-dev
  nlohmann-json3-dev
  zlib1g-dev  # CRC-32 of map files
  libgtest-dev libgmock-dev
  libbenchmark-dev
  libopen3d-dev  # bench/tsdf_peer_bench: Open3D's VoxelBlockGrid as the TSDF peer (the build skips it without)
  clang libclang-rt-14-dev  # scripts/sanitize.sh: ASan/UBSan/TSan with float-cast-overflow, libFuzzer
  libopenblas0-pthread  # an optimised libblas.so.3 for libtorch (Debian links it to the reference BLAS otherwise)
  libtorch-dev  # RAFT-Stereo matcher (optional for the build: -DCONFMAP_WITH_TORCH=OFF)
  # ROS 1 (optional for the build: -DCONFMAP_WITH_ROS=OFF): bags, the live node, their tests
  libroscpp-dev librosbag-storage-dev libcv-bridge-dev libtf2-dev libtf2-ros-dev libtf2-msgs-dev
  libsensor-msgs-dev libnav-msgs-dev libgeometry-msgs-dev libvisualization-msgs-dev libstd-srvs-dev
  libmessage-filters-dev python3-rosmaster python3-rosbag python3-sensor-msgs python3-geometry-msgs
  python3-roslaunch python3-std-msgs python3-nav-msgs python3-tf2-msgs
  # The Python module (optional for the build: -DCONFMAP_WITH_PYTHON=OFF), its tests and examples,
  # and `pip install .` from the source tree
  python3-dev pybind11-dev python3-numpy python3-pytest python3-pil python3-matplotlib
  python3-distributed python3-yaml  # confmap.batch: dives on a Dask cluster
  python3-pip python3-setuptools python3-wheel
  # The browser viewer's tests: headless Chromium (WebGL through SwiftShader)
  chromium
)
# Node.js bundles the viewer (three.js) at build time; a machine with its own Node.js and npm
# (NodeSource's nodejs package carries npm) keeps them, otherwise Debian's are installed.
command -v node >/dev/null 2>&1 || packages+=(nodejs)
command -v npm >/dev/null 2>&1 || packages+=(npm)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
else
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  echo "install-deps: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The viewer's npm packages, exactly as the lock file pins them; again only when the lock changed.
web=confmap/viz/web
if ! cmp -s "$web/package-lock.json" "$web/node_modules/.package-lock.json.installed" 2>/dev/null; then
  echo "install-deps: npm ci in $web"
  (cd "$web" && npm ci --no-audit --no-fund --loglevel=error)
  cp "$web/package-lock.json" "$web/node_modules/.package-lock.json.installed"
else
  echo "install-deps: npm packages in $web present"
fi
