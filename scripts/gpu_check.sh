#!/usr/bin/env bash
# The GPU checks of a fresh checkout on a CUDA machine, in under 10 minutes (docs/render.md, "On a GPU"):
#   1 setup   make setup-cuda (torch, smaga with its `cuda` extra: gsplat)
#   2 device  torch sees a CUDA device and gsplat imports
#   3 parity  pytest -m gpu tests/gpu/test_gsplat_parity.py: gsplat against the C++ CPU rasterizer
#   4 bench   smaga bench render at 10k and 40k Gaussians, --device cuda beside --device cpu
#   5 repro   pytest -m gpu tests/gpu/test_pipeline_cuda.py: the tiny profile's `dvc repro` with device=cuda
# then one summary. Each step has its own log and timeout, all within BUDGET_S; a failed step does not stop the
# later ones (unless setup or the device check failed). Exit status: 0 when every step passed.
# gsplat JIT-compiles its CUDA kernels on first use: nvcc (the CUDA toolkit) must be on PATH.
set -euo pipefail

cd "$(dirname "$0")/.."
LOGS=${GPU_CHECK_LOGS:-build/gpu_check}
BUDGET_S=${GPU_CHECK_BUDGET_S:-570}
BIN=.venv/bin
mkdir -p "$LOGS"
START=$(date +%s)
declare -a SUMMARY=()
FAILED=0

# step NAME TIMEOUT_S COMMAND...: run COMMAND under `timeout` (capped by what is left of BUDGET_S), log to
# $LOGS/NAME.log, record ok / FAIL (rc) / TIMEOUT in the summary; returns the command's status
step() {
  local name=$1 limit=$2 left rc t0
  shift 2
  left=$((BUDGET_S - ($(date +%s) - START)))
  ((left < limit)) && limit=$left
  if ((limit <= 0)); then
    SUMMARY+=("$(printf '%-7s %-12s %5s s  %s' "$name" "NO TIME" 0 "budget of ${BUDGET_S} s spent")")
    FAILED=1
    return 1
  fi
  t0=$(date +%s)
  echo "== $name (timeout ${limit} s): $*" | tee "$LOGS/$name.log"
  set +e
  timeout --kill-after=10 "$limit" "$@" >>"$LOGS/$name.log" 2>&1
  rc=$?
  set -e
  local status=ok
  if ((rc == 124 || rc == 137)); then status=TIMEOUT; elif ((rc != 0)); then status="FAIL ($rc)"; fi
  ((rc == 0)) || FAILED=1
  SUMMARY+=("$(printf '%-7s %-12s %5s s  %s' "$name" "$status" $(($(date +%s) - t0)) "$LOGS/$name.log")")
  return $rc
}

summary() {
  echo
  echo "== gpu_check summary ($(($(date +%s) - START)) s; logs in $LOGS)"
  printf '%s\n' "${SUMMARY[@]}"
  for f in "$LOGS"/bench-*.json; do
    [[ -s $f ]] || continue
    "$BIN/python" - "$f" <<'PY' || true
import json, sys
for c in json.load(open(sys.argv[1])):
    print(f"bench   {c['device']:4} N={c['n']:>6} {c['size']}^2  {c['backend']} {c['median_ms']:.1f} ms  "
          f"{c['reference_backend']} {c['torch_median_ms']:.1f} ms  img {c['max_abs_image_diff']:.1e}  "
          f"grad {c['max_rel_grad_diff']:.1e}")
PY
  done
  if ((FAILED)); then echo "gpu_check: FAILED"; else echo "gpu_check: all steps passed"; fi
}
trap summary EXIT

command -v nvcc >/dev/null || echo "warning: nvcc not on PATH; gsplat cannot build its CUDA kernels" | tee "$LOGS/nvcc.log"
if ! step setup 240 make setup-cuda; then exit 1; fi
if ! step device 60 "$BIN/python" -c 'import torch, gsplat; assert torch.cuda.is_available(), "no CUDA device";
print(torch.__version__, torch.version.cuda, torch.cuda.get_device_name(0), "gsplat", gsplat.__version__)'; then
  exit 1
fi
export PATH="$PWD/$BIN:$PATH"
step parity 180 pytest -p no:cacheprovider -q -m gpu -rs tests/gpu/test_gsplat_parity.py || true
for device in cuda cpu; do
  step "bench-$device" 150 bash -c "smaga bench render --device $device --n 10000 40000 --sizes 128 \
    --repeats 5 --torch-repeats 1 --threads \$(nproc) --json > $LOGS/bench-$device.json" || true
done
step repro 300 pytest -p no:cacheprovider -q -m gpu -rs tests/gpu/test_pipeline_cuda.py || true
((FAILED == 0))
