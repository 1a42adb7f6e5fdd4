#!/usr/bin/env bash
# The strategy study (docs/strategies.md), reproducible by this one script after building
# build/app/lfcvr (LFC_BUILD_BENCHMARKS=ON, the default):
#   scripts/bench-strategies.sh pages [OUT] [LIGHT_FIELD]
#       every generated trace kind at 16 and 64 pages per frame (deterministic budgets:
#       byte-identical frames.csv run to run);
#   scripts/bench-strategies.sh time [OUT] [LIGHT_FIELD] [UPLOAD] [TRACES] [BUDGETS]
#       time budgets (default 1 2 4 8 ms) charging each strategy its page tests,
#       integration, selection and uploads, with the upload cost of UPLOAD (cpu: the
#       measured memcpy, the CPU backend; pcie: + modelled PCIe transfers, the CUDA
#       backend's cost on a machine without a GPU); probability plans ahead on a worker,
#       frames paced at 25 frames/s. TRACES: all (every kind + the adversarial traces) or
#       a space-separated list of names (see traces below).
#   scripts/bench-strategies.sh quick OUT
#       a small version for the test suite (two traces, 40 frames, one time budget).
# STRATEGIES=a,b,... runs a subset (default on-demand,lru,lru-index,perspective-dr,probability).
# Each run writes OUT/<trace>-<budget>/ (frames.csv, timings.csv, summary.md/json, chart)
# and the combined table OUT/strategies.md.
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-pages}
out=${2:-out/strategies-$mode}
lf=${3:-spherical:cameras=1000,width=640,page=64}
upload=${4:-cpu}
lfcvr=${LFCVR:-build/app/lfcvr}
kinds=(orbit accelerate decelerate reversal zigzag jumps zoom-in zoom-out focus-sweep aperture-sweep session)
adversarial=(random-view jump-every-5 reversal-every-3 spin-180 spin-720 orbit-2500 session-2500)
strategies=${STRATEGIES:-on-demand,lru,lru-index,perspective-dr,probability}
frames=250
case "$mode" in
  pages) budgets=(16pages 64pages); traces=("${kinds[@]}") ;;
  time)
    read -r -a budgets <<<"${6:-1ms 2ms 4ms 8ms}"
    if [[ "${5:-all}" == all ]]; then traces=("${kinds[@]}" "${adversarial[@]}"); else read -r -a traces <<<"$5"; fi ;;
  quick) budgets=(2ms); traces=(orbit jump-every-5); frames=40; lf=spherical:cameras=200,width=256,page=32 ;;
  *) echo "usage: $0 pages|time|quick [OUT] ..." >&2; exit 2 ;;
esac
mkdir -p "$out/traces"

# Traces: the generator's kinds, and the adversarial ones of issue 11.
make_trace() {
  local name=$1 file=$out/traces/$1.json
  local common=(--aperture 1.5 --frames "$frames" --out "$file")
  case "$name" in
    random-view) python_trace "$name" 1 ;;        # a new random view every frame
    jump-every-5) python_trace "$name" 5 ;;       # a random jump every 5 frames
    reversal-every-3) "$lfcvr" trace generate --kind zigzag --zigzag-period "$(awk "BEGIN{print 6/25}")" "${common[@]}" >/dev/null ;;
    spin-180) "$lfcvr" trace generate --kind orbit --speed 180 "${common[@]}" >/dev/null ;;
    spin-720) "$lfcvr" trace generate --kind orbit --speed 720 "${common[@]}" >/dev/null ;;
    orbit-2500) "$lfcvr" trace generate --kind orbit --aperture 1.5 --frames 2500 --out "$file" >/dev/null ;;
    session-2500) "$lfcvr" trace generate --kind session --aperture 1.5 --frames 2500 --out "$file" >/dev/null ;;
    *) "$lfcvr" trace generate --kind "$name" "${common[@]}" >/dev/null ;;
  esac
}
# Seeded random directions (uniform on the sphere, |elevation| <= 60) held for EVERY frames.
python_trace() {
  /usr/bin/python3 - "$out/traces/$1.json" "$1" "$2" "$frames" <<'PY'
import json, math, random, sys
path, name, every, frames = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
rng = random.Random(11)
az, el, out = 30.0, 30.0, []
for i in range(frames):
    if i > 0 and i % every == 0:
        az = rng.uniform(-180.0, 180.0)
        el = math.degrees(math.asin(rng.uniform(-math.sin(math.radians(60)), math.sin(math.radians(60)))))
    out.append({"time": i / 25.0, "azimuth": az, "elevation": el, "distance": 3, "fov": 30,
                "focus": 0, "aperture": 1.5})
gen = f"scripts/bench-strategies.sh: random view every {every} frame(s), seed 11"
json.dump({"format": "lfcvr-trace", "version": 1, "name": name, "generator": gen,
           "frame_rate": 25, "frames": out}, open(path, "w"), indent=0)
PY
}

t0=$(date +%s)
for name in "${traces[@]}"; do
  make_trace "$name"
  for budget in "${budgets[@]}"; do
    "$lfcvr" bench strategies --synthetic "$lf" --trace "$out/traces/$name.json" --budget "$budget" \
      --strategies "$strategies" --cache-size 160MB --upload-cost "$upload" \
      --out "$out/$name-$budget" >/dev/null
    echo "done: $name at $budget ($(($(date +%s) - t0)) s)"
  done
done
/usr/bin/python3 - "$out" "$lf" "$upload" "$mode" "${budgets[*]}" "${traces[@]}" <<'PY'
import csv, json, math, sys
def warm_ratio(frames_csv, pages):
    rows = list(csv.DictReader(open(frames_csv)))
    first = next(r for r in rows if r["frame"] == "0")
    cold = math.ceil(int(first["required"]) / pages)
    mean = {}
    for name in ("lru", "probability"):
        m = [float(r["missing_ray_contribution"]) for r in rows
             if r["strategy"] == name and int(r["frame"]) >= cold]
        mean[name] = sum(m) / len(m) if m else 0.0
    l, p = mean["lru"], mean["probability"]
    r = f"{p / l:.2f}" if l > 0 else ("=" if p == 0 else "inf")
    return f"{r}: {100 * p:.3f} / {100 * l:.3f} % from frame {cold}"
out, lf, upload, mode, budgets, traces = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5].split(), sys.argv[6:]
ran = {s["strategy"] for s in json.load(open(f"{out}/{traces[0]}-{budgets[0]}/summary.json"))["strategies"]}
names = [n for n in ["on-demand", "lru", "lru-index", "perspective-dr", "probability"] if n in ran]
rows = [f"# Strategy study ({mode} budgets): mean / worst missing ray contribution (%)\n",
        f"Light field `{lf}`, cache 160 MB, aperture 1.5, 25 frames/s, uploads `{upload}`. "
        "Step = the strategy's critical path per frame, median / p99 / max ms; probability's "
        "forecast runs on a worker under time budgets (median / p99 ms, late = frames whose "
        "forecast was not ready, planned like lru).\n",
        "| trace | budget | " + " | ".join(names) + " | prob / lru (page budgets: after the cold start, prob / lru %) |",
        "|---|---|" + "---|" * len(names) + "---|"]
steps = ["", "| trace | budget | " + " | ".join(names) + " | probability forecast, late |",
         "|---|---|" + "---|" * len(names) + "---|"]
for t in traces:
    for b in budgets:
        d = json.load(open(f"{out}/{t}-{b}/summary.json"))
        by = {s["strategy"]: s for s in d["strategies"]}
        cells = [f"{100*by[n]['mean_degradation']:.1f} / {100*by[n]['worst_degradation']:.1f}" for n in names]
        lru = by["lru"]["mean_degradation"]
        pr = by["probability"]["mean_degradation"]
        ratio = f"{pr / lru:.2f}" if lru > 0 else ("=" if pr == 0 else "inf")
        if b.endswith("pages"):
            # After the cold start: the frames from the one where the first view's pages could
            # all have been loaded at this budget (the same frames for every strategy; before
            # it every caching strategy loads the same heaviest pages of an empty cache).
            ratio += " (warm " + warm_ratio(f"{out}/{t}-{b}/frames.csv", int(b[:-5])) + ")"
        rows.append(f"| {t} | {b} | " + " | ".join(cells) + f" | {ratio} |")
        st = [f"{by[n]['median_strategy_ms']:.2f} / {by[n]['p99_strategy_ms']:.2f} / {by[n]['max_strategy_ms']:.1f}" for n in names]
        p = by["probability"]
        fc = (f"{p['median_forecast_ms']:.2f} / {p['p99_forecast_ms']:.2f}, {p['late_frames']}"
              if p.get("forecast_frames", 0) else "-")
        steps.append(f"| {t} | {b} | " + " | ".join(st) + f" | {fc} |")
text = "\n".join(rows + steps) + "\n"
open(f"{out}/strategies.md", "w").write(text)
print(text)
PY
