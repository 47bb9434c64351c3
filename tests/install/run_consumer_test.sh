#!/usr/bin/env bash
# `cmake --install` into a temporary prefix, then the tree is moved elsewhere
# (it must be relocatable) and a tiny consumer project finds the package at its
# new place, includes <diffeocert/...>, links diffeocert::diffeocert and runs;
# the installed binary and Python module run too. No installed text file may
# name this machine's source, build or reference-material directory.
#   run_consumer_test.sh BUILD_DIR SOURCE_DIR SHARED_DIR PYTHON PYTHON_INSTALL_DIR
set -euo pipefail
build=$1 source=$2 shared=$3 python=$4 pydir=$5
work=$(mktemp -d /tmp/diffeocert-install-XXXXXX)
trap 'rm -rf "$work"' EXIT
prefix=$work/prefix
cmake --install "$build" --prefix "$prefix" > "$work/install.log"
for f in bin/diffeocert lib/cmake/diffeocert/diffeocertConfig.cmake lib/cmake/diffeocert/diffeocertConfigVersion.cmake \
         lib/cmake/diffeocert/diffeocertTargets.cmake include/diffeocert/src/bilipnet.h \
         include/diffeocert/api/certify_job.h include/diffeocert/version.h; do
  [ -e "$prefix/$f" ] || { echo "not installed: $f"; exit 1; }
done
# Internal headers stay out.
[ ! -e "$prefix/include/diffeocert/geometry/safe_set_internal.h" ] || { echo "internal header installed"; exit 1; }
# Relocatable: move the whole tree; nothing may point back to where it was built.
moved=$work/moved-prefix
mv "$prefix" "$moved"
prefix=$moved
for dir in "$(cd "$source" && pwd -P)" "$(cd "$build" && pwd -P)" "$(cd "$shared" && pwd -P)" "$work/prefix"; do
  if grep -rIlF -- "$dir" "$prefix"; then
    echo "installed files above name a build-machine path: $dir"
    exit 1
  fi
done
"$prefix/bin/diffeocert" --version
cmake -S "$source/tests/install/consumer" -B "$work/consumer" -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_PREFIX_PATH="$prefix" > "$work/configure.log" || { cat "$work/configure.log"; exit 1; }
cmake --build "$work/consumer" -j2 > "$work/build.log" || { cat "$work/build.log"; exit 1; }
"$work/consumer/consumer" "$shared/testvectors/tv_small.safetensors" "$shared/testvectors/tv_small.json"
if [ -d "$prefix/$pydir/diffeocert" ]; then
  (cd "$work" && PYTHONPATH="$prefix/$pydir" "$python" -c "
import diffeocert, numpy as np
m = diffeocert.load_model('$shared/testvectors/tv_small.safetensors')
g, J = m.eval(np.array([[0.25, 0.5]]))
assert diffeocert.__file__.startswith('$prefix'), diffeocert.__file__
print('python module', diffeocert.__version__, 'from', diffeocert.__file__, g)
")
else
  echo "no Python module in the install tree (built without it)"
fi
echo "install tree and consumer OK"
