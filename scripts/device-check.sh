#!/usr/bin/env bash
# flowlight's device check (issue 16, item 7; docs/device.md): on every OpenCL device and
# every EGL device this machine has, the conformance vectors and the cross-backend tests,
# then the frame benchmark (benchmarks/frame.py) at the issue's sizes and the view's frame
# without its window at 1920x1080 (benchmarks/view_headless.py) on the fastest devices
# found, and a short summary to paste into the docs.
#
#   scripts/device-check.sh [--quick] [--list] [--dry-run] [--no-bench] [--record] [--motion] [--out DIR]
#
#   --quick     a reduced run (the frame tests only, the benchmarks' --quick sizes): what CI
#               and a machine without a GPU can afford; also FLOWLIGHT_DEVICE_CHECK_QUICK=1
#   --list      print the devices found and stop
#   --dry-run   print the devices and every command it would run, run none
#   --no-bench  the tests only
#   --record    the benchmarks write benchmarks/frame-device.json and
#               benchmarks/view_headless-device.json and render them into docs/device.md's
#               sections frame-device and view_headless-device (added if missing); commit them
#   --motion    also the study's motion section on this machine (its 60 fps answer):
#               flowlight study --section motion over a copy of docs/study/results.json
#               in OUT/study (about 10 minutes on 2 CPU cores)
#   --out DIR   logs, the benchmarks' JSON and summary.md (default $TMPDIR/flowlight-device-check)
#
# Environment: PY (the Python; default .venv/bin/python, else python3), FLOWLIGHT_DEVICE_CHECK_TIMEOUT
# (seconds per pytest or benchmark run, default 600). The device of each run is chosen with
# FLOWLIGHT_OPENCL_DEVICE=P:D (flowlight/backends/opencl/device.py) and GLCONTEXT_DEVICE_INDEX=I
# (glcontext's EGL device). Exit status: 0 when every run passed, 1 when one failed, 2 for usage.
set -u
usage() { sed -n '2,26p' "$0" | sed 's/^# \{0,1\}//'; }

quick=${FLOWLIGHT_DEVICE_CHECK_QUICK:-0}
list=0 dry=0 bench=1 record=0 motion=0 out=""
while [ $# -gt 0 ]; do
    case "$1" in
        --quick) quick=1 ;;
        --list) list=1 ;;
        --dry-run) dry=1 ;;
        --no-bench) bench=0 ;;
        --motion) motion=1 ;;
        --record) record=1 ;;
        --out) [ $# -ge 2 ] || { echo "device-check: --out needs a folder" >&2; exit 2; }; out=$2; shift ;;
        --out=*) out=${1#--out=} ;;
        -h|--help) usage; exit 0 ;;
        *) echo "device-check: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
    shift
done
[ "$quick" = 1 ] || quick=0

root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root" || exit 2
if [ -z "${PY:-}" ]; then
    if [ -x .venv/bin/python ]; then PY=.venv/bin/python; else PY=python3; fi
fi
export PYTHONPATH="$root${PYTHONPATH:+:$PYTHONPATH}" PYTHONUNBUFFERED=1
out=${out:-${TMPDIR:-/tmp}/flowlight-device-check}
mkdir -p "$out" || exit 2
limit=${FLOWLIGHT_DEVICE_CHECK_TIMEOUT:-600}
timeout_cmd=""
command -v timeout >/dev/null 2>&1 && timeout_cmd="timeout $limit"

# Drivers a bare GPU machine carries but has not registered (docs/device.md): NVIDIA's EGL
# vendor file beside Mesa's, and NVIDIA's OpenCL library beside the PoCL that pyopencl's
# wheel brings. Nothing changes where they are registered already, or absent.
nvidia=/usr/local/nvidia
if [ -z "${__EGL_VENDOR_LIBRARY_FILENAMES:-}${__EGL_VENDOR_LIBRARY_DIRS:-}" ] && [ -d $nvidia/share/glvnd/egl_vendor.d ]; then
    export __EGL_VENDOR_LIBRARY_DIRS="$nvidia/share/glvnd/egl_vendor.d:/etc/glvnd/egl_vendor.d:/usr/share/glvnd/egl_vendor.d"
    echo "device-check: EGL vendors from $__EGL_VENDOR_LIBRARY_DIRS"
fi
if [ -z "${OCL_ICD_VENDORS:-}" ] && ! grep -qsi nvidia /etc/OpenCL/vendors/*.icd; then
    libcl=$( (ldconfig -p 2>/dev/null | awk '/libnvidia-opencl\.so\.1/ {print $NF; exit}'); \
             ls $nvidia/lib64/libnvidia-opencl.so.1 $nvidia/lib/libnvidia-opencl.so.1 2>/dev/null | head -1)
    libcl=$(printf '%s\n' "$libcl" | sed -n 1p)
    if [ -n "$libcl" ]; then
        mkdir -p "$out/icd"
        echo "$libcl" > "$out/icd/nvidia.icd"
        "$PY" - "$out/icd" <<'EOF'
import glob, os, sys
try:
    import pyopencl
except ImportError:
    sys.exit(0)
for icd in glob.glob(os.path.join(os.path.dirname(pyopencl.__file__), ".libs", "*.icd")):
    lib = open(icd).read().strip()
    path = lib if os.path.isabs(lib) else os.path.join(os.path.dirname(icd), lib)
    open(os.path.join(sys.argv[1], os.path.basename(icd)), "w").write(path + "\n")
EOF
        export OCL_ICD_VENDORS="$out/icd"
        echo "device-check: OpenCL vendors from $OCL_ICD_VENDORS ($(cat "$out"/icd/*.icd | tr '\n' ' '))"
    fi
fi

# ------------------------------------------------------------------ the devices
"$PY" scripts/device_probe.py > "$out/devices.tsv" 2> "$out/devices.err" || {
    echo "device-check: scripts/device_probe.py failed:" >&2; cat "$out/devices.err" >&2; exit 1; }
opencl=() opencl_names=() opencl_types=() egl=() egl_names=()
while IFS=$'\t' read -r kind id name extra; do
    [ "$id" = none ] && { echo "device-check: no $kind device ($name)"; continue; }
    if [ "$kind" = opencl ]; then
        dup=0
        for seen in "${opencl_names[@]+"${opencl_names[@]}"}"; do [ "$seen" = "$name" ] && dup=1; done
        [ $dup = 1 ] && continue  # one driver registered twice
        opencl+=("$id"); opencl_names+=("$name"); opencl_types+=("$extra")
    else
        egl+=("$id"); egl_names+=("$name")
    fi
done < "$out/devices.tsv"
echo "device-check: $(date -u '+%Y-%m-%d %H:%M:%S') UTC on $(uname -n), $(nproc 2>/dev/null || echo '?') CPUs, load $(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null)"
for i in "${!opencl[@]}"; do echo "  OpenCL ${opencl[$i]}: ${opencl_names[$i]} (${opencl_types[$i]})"; done
for i in "${!egl[@]}"; do echo "  EGL ${egl[$i]}: ${egl_names[$i]}"; done
[ $list = 1 ] && exit 0

# the fastest device of each kind for the benchmark: a GPU where there is one
bench_cl="" bench_egl=""
for i in "${!opencl[@]}"; do
    case "${opencl_types[$i]}" in *GPU*) bench_cl=${opencl[$i]}; break ;; esac
done
for i in "${!egl[@]}"; do
    case "${egl_names[$i]}" in *llvmpipe*|*softpipe*|*swrast*|*"Software Rasterizer"*) ;; *) bench_egl=${egl[$i]}; break ;; esac
done

# ------------------------------------------------------------------ the runs
if [ $quick = 1 ]; then
    reference_tests="tests/test_conformance.py"
    opencl_tests="tests/test_frame.py tests/test_frame_clear.py"
    gl_tests="tests/test_frame.py tests/test_frame_clear.py"
    bench_args="--quick"
    view_args="--quick"
else
    reference_tests="tests/test_conformance.py tests/test_lpv_reference.py"
    opencl_tests="tests/test_conformance.py tests/test_opencl.py tests/test_lpv_opencl.py tests/test_frame.py tests/test_frame_clear.py tests/test_lpv_device_frame.py"
    gl_tests="tests/test_conformance.py tests/test_gl.py tests/test_lpv_gl.py tests/test_frame.py tests/test_frame_clear.py tests/test_lpv_device_frame.py"
    bench_args="--sizes 2d-256,2d-1024,3d-32,3d-64,3d-128 --frames 2"
    view_args="--cells 24,64 --sizes 1920x1080,1280x800"
fi
bench_json="$out/frame.json"
bench_doc=""
view_json="$out/view_headless.json"
view_doc=""
if [ $record = 1 ]; then
    bench_json=benchmarks/frame-device.json
    bench_doc="--doc docs/device.md"
    view_json=benchmarks/view_headless-device.json
    view_doc="--doc docs/device.md"
fi

names=() envs=() commands=()
add() { names+=("$1"); envs+=("$2"); commands+=("$3"); }
pytest="$PY -m pytest -q -p no:cacheprovider"
add "reference (conformance vectors)" "" "$pytest $reference_tests"
for i in "${!opencl[@]}"; do
    add "OpenCL ${opencl[$i]} ${opencl_names[$i]}" "FLOWLIGHT_OPENCL_DEVICE=${opencl[$i]}" "$pytest $opencl_tests"
done
for i in "${!egl[@]}"; do
    add "EGL ${egl[$i]} ${egl_names[$i]}" "GLCONTEXT_DEVICE_INDEX=${egl[$i]}" "$pytest $gl_tests"
done
if [ $bench = 1 ]; then
    add "frame benchmark" "FLOWLIGHT_OPENCL_DEVICE=$bench_cl GLCONTEXT_DEVICE_INDEX=${bench_egl:-0}" \
        "$PY benchmarks/frame.py $bench_args --json $bench_json $bench_doc"
    # the view's frame without its window (no display on a GPU machine): the light on the engine
    # the view's --backend auto chooses, the 3D view drawn at 1920x1080 on the EGL device (docs/device.md)
    add "view benchmark" "FLOWLIGHT_OPENCL_DEVICE=$bench_cl GLCONTEXT_DEVICE_INDEX=${bench_egl:-0}" \
        "$PY benchmarks/view_headless.py $view_args --json $view_json $view_doc"
fi

if [ $motion = 1 ]; then
    add "motion study" "FLOWLIGHT_OPENCL_DEVICE=$bench_cl GLCONTEXT_DEVICE_INDEX=${bench_egl:-0}" \
        "$PY -m flowlight study --out $out/study --section motion"
fi

if [ $dry = 1 ]; then
    for i in "${!names[@]}"; do echo "${names[$i]}: ${envs[$i]:+${envs[$i]} }${commands[$i]}"; done
    exit 0
fi

if [ $record = 1 ]; then
    for section in frame-device view_headless-device; do
        grep -q "<!-- begin: $section " docs/device.md ||
            printf '\n<!-- begin: %s (generated by X from Y; do not edit) -->\n<!-- end: %s -->\n' $section $section >> docs/device.md
    done
fi

if [ $motion = 1 ]; then
    mkdir -p "$out/study" && cp docs/study/results.json "$out/study/results.json" || exit 2
fi

status=0 results=()
for i in "${!names[@]}"; do
    log="$out/run-$i.log"
    echo "== ${names[$i]}: ${envs[$i]:+${envs[$i]} }${commands[$i]}"
    start=$SECONDS
    # shellcheck disable=SC2086 - the words are ours
    env ${envs[$i]} $timeout_cmd ${commands[$i]} > "$log" 2>&1
    rc=$?
    took=$((SECONDS - start))
    last=$(grep -E '(passed|failed|error|skipped|no tests ran)' "$log" | tail -1 | tr -d '=' | sed 's/^ *//')
    [ $rc = 0 ] && verdict=pass || { verdict="FAIL (exit $rc)"; status=1; }
    [ $rc = 124 ] && verdict="FAIL (over ${limit}s)"
    results+=("${names[$i]}: $verdict${last:+, $last}, ${took}s")
    echo "   $verdict ${last:+($last) }in ${took}s, log $log"
    [ $rc = 0 ] || tail -15 "$log" | sed 's/^/   | /'
done

# ------------------------------------------------------------------ the summary
{
    echo "### Device check, $(date -u '+%Y-%m-%d %H:%M') UTC"
    echo
    echo "\`scripts/device-check.sh$([ $quick = 1 ] && echo ' --quick')\` on $(uname -n), $(nproc 2>/dev/null || echo '?') CPUs, load average $(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null) at the end."
    echo
    for line in "${results[@]}"; do echo "- $line"; done
    if [ $bench = 1 ] && [ -f "$bench_json" ]; then
        echo
        "$PY" - "$bench_json" <<'EOF'
import json, sys
doc = json.load(open(sys.argv[1]))
rows = doc["rows"]
sizes = [r["size"] for r in rows if r["size"].startswith("3d-")]
largest = max(sizes, key=lambda s: int(s.split("-")[1]), default=None)
for r in rows:
    if r["size"] == largest and r["path"] == "device":
        aim = " (the aim on a GPU: under 4 ms)" if largest == "3d-128" else ""
        print(f"- {largest.replace('3d-', '')}^3 frame, {r.get('device', r['backend'])}: "
              f"{r['frame'] * 1e3:.2f} ms, of it {r['iterations'] * 1e3:.2f} ms the {doc['iterations']} iterations{aim}")
print(f"- the whole table: {sys.argv[1]} (render it with `benchmarks/frame.py --from-json {sys.argv[1]}`)")
EOF
        echo
        "$PY" benchmarks/frame.py --from-json "$bench_json" | sed -n '/^Against the issue/,$p'
    fi
    if [ $bench = 1 ] && [ -f "$view_json" ]; then
        echo
        "$PY" - "$view_json" <<'EOF'
import json, sys
doc = json.load(open(sys.argv[1]))
for r in doc["rows"]:
    if r["size"] == doc["rows"][0]["size"]:
        p = r["parts_ms"]
        print(f"- the view at {r['size'].replace('x', ' x ')}, {r['scene']} ({r['cells']}^3), {r['backend']} {r['display']} "
              f"({r['device']}; GL {doc['gl']['renderer']}): {r['frame_ms']:.2f} ms a frame ({r['fps']:.1f} fps), "
              f"light {p['light']:.2f}, read-out {p['read-out']:.2f}, draw {p['draw']:.2f} ms")
EOF
        "$PY" benchmarks/view_headless.py --from-json "$view_json" | grep -E '^(Against issue 24|Issue 24|Beside the baseline)' | sed 's/^/- /'
        echo "- the whole table: $view_json (render it with \`benchmarks/view_headless.py --from-json $view_json\`)"
    fi
    if [ $motion = 1 ] && [ -f "$out/study/study.md" ]; then
        echo
        echo "The motion study on this machine ($out/study/study.md):"
        echo
        grep -m 2 '^At 60 fps' "$out/study/study.md" | sed 's/^/- /'
    fi
} > "$out/summary.md"
echo
cat "$out/summary.md"
exit $status
