#!/bin/sh
# Installs the built project into a temporary prefix, builds
# examples/consumer against the exported CMake package and runs it.
#   install_consumer_test.sh SOURCE_DIR BINARY_DIR
set -eu
source_dir=$1
binary_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$binary_dir" --prefix "$work/prefix" > "$work/install.log"
cmake -S "$source_dir/examples/consumer" -B "$work/build" \
  -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release > "$work/configure.log"
cmake --build "$work/build" -j2 > "$work/build.log"
"$work/build/consumer" "$source_dir/data/hand.json" > "$work/consumer.log"
cat "$work/consumer.log"
grep -q "Local IK: cost" "$work/consumer.log"
# The installed ik_tool runs the documented demo from any folder: data/...
# resolves to <prefix>/share/ceres_ik/ (tools/cli_flags.h).
if [ -x "$work/prefix/bin/ik_tool" ]; then
  test -f "$work/prefix/share/ceres_ik/hand.json"
  test -f "$work/prefix/share/ceres_ik/hand.flags"
  (cd "$work" && "$work/prefix/bin/ik_tool" --flagfile=data/hand.flags --quiet)
  (cd "$work" && "$work/prefix/bin/ik_tool" --skeleton=data/hand.json \
     --observations=data/hand_observations.json --quiet)
  echo "installed ik_tool ran its demo and the example observations"
fi
