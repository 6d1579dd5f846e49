# Sourced by scripts/env.sh. numba's on-disk cache checks only the stamp of the file that defines
# a kernel, not the modules it inlines (layout constants, fractional operators, the plant), so a
# `git pull` or merge that edits an inlined module leaves kernels that silently compute the old
# law (seen while merging the anti-windup and suite branches: the extra delay ignored, x floor 24).
# Here the caches of the kernel packages are dropped whenever any of their sources changed since
# the caches were made: the next run recompiles (minutes), never reuses a stale kernel.
_qac_numba_cache_guard() {
  local root=$1 stamp want have
  stamp="$root/build/numba_sources.sha256"
  want=$(cd "$root/src" && find quad_attitude_control/quad_attitude_control quad_plant_sim/quad_plant_sim \
           quad_tuning/quad_tuning quad_experiments/quad_experiments \
           quad_identification/quad_identification -name '*.py' -print0 2>/dev/null \
         | sort -z | xargs -0 sha256sum | sha256sum | cut -d' ' -f1) || true
  have=$(cat "$stamp" 2>/dev/null || true)
  [[ "$want" == "$have" ]] && return 0
  find "$root/src" -path '*/__pycache__/*' \( -name '*.nbi' -o -name '*.nbc' \) -delete 2>/dev/null || true
  mkdir -p "$root/build" && echo "$want" > "$stamp"
}
