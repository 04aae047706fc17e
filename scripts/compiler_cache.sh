# compiler_cache.sh - sourced by build.sh and fuzz.sh. Sets HGP_CACHE_FLAGS, the cmake
# arguments that compile through ccache when it is installed and its cache directory is
# writable (HGP_CCACHE=0: never), so a second clone, or a rebuild after a small change,
# recompiles only what changed.
# The cache is shared between clones of the repository: ccache keys paths under it relative to
# its root (CCACHE_BASEDIR), and the objects name files from that root (HGP_RELATIVE_FILE_NAMES:
# __FILE__ and the line tables of -g1, so a cached object says nothing of the clone it was
# compiled in). A path compiled into a value (data_files.cpp's source directory) still differs
# between clones, and so still recompiles. The precompiled headers of the tests need the
# sloppiness ccache's manual gives for them.
hgp_cache_flags() {
  local repo=$1 cache_dir
  HGP_CACHE_FLAGS=(-DCMAKE_C_COMPILER_LAUNCHER= -DCMAKE_CXX_COMPILER_LAUNCHER= -DHGP_RELATIVE_FILE_NAMES=OFF)
  [ "${HGP_CCACHE:-1}" != 0 ] && command -v ccache >/dev/null || return 0
  cache_dir=$(ccache --get-config cache_dir 2>/dev/null) || return 0
  mkdir -p "$cache_dir" 2>/dev/null && [ -w "$cache_dir" ] || return 0
  local launcher="/usr/bin/env;CCACHE_BASEDIR=$repo;CCACHE_NOHASHDIR=true"
  launcher+=";CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime;ccache"
  HGP_CACHE_FLAGS=("-DCMAKE_C_COMPILER_LAUNCHER=$launcher" "-DCMAKE_CXX_COMPILER_LAUNCHER=$launcher"
                   -DHGP_RELATIVE_FILE_NAMES=ON)
  echo "build: through ccache, cache in $cache_dir (HGP_CCACHE=0 compiles afresh)"
}
