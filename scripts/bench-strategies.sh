#!/usr/bin/env bash
# The strategy study by hand (issue: caching framework): every generated trace kind at two
# per-frame budgets, all four strategies, on a pixel-free spherical light field with the
# product's geometry, page testing and ray sampling. Writes each run's CSV/chart/summary
# under OUT/<trace>-<budget>/ and one combined table OUT/strategies.md.
#   scripts/bench-strategies.sh [OUT] [LIGHT_FIELD]    (after building build/app/lfcvr)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/strategies}
lf=${2:-spherical:cameras=1000,width=640,page=64}
lfcvr=build/app/lfcvr
budgets=(16pages 64pages)
kinds=(orbit accelerate decelerate reversal zigzag jumps zoom-in zoom-out focus-sweep aperture-sweep session)
mkdir -p "$out"
for kind in "${kinds[@]}"; do
  "$lfcvr" trace generate --kind "$kind" --aperture 1.5 --out "$out/$kind.json" >/dev/null
  for budget in "${budgets[@]}"; do
    "$lfcvr" bench strategies --synthetic "$lf" --trace "$out/$kind.json" --budget "$budget" \
      --cache-size 160MB --out "$out/$kind-$budget" >/dev/null
    echo "done: $kind at $budget"
  done
done
/usr/bin/python3 - "$out" "$lf" "${budgets[@]}" <<'PY'
import json, sys
out, lf, budgets = sys.argv[1], sys.argv[2], sys.argv[3:]
kinds = ["orbit", "accelerate", "decelerate", "reversal", "zigzag", "jumps", "zoom-in",
         "zoom-out", "focus-sweep", "aperture-sweep", "session"]
names = ["on-demand", "lru", "perspective-dr", "probability"]
rows = [f"# Strategy study: mean / worst missing ray contribution (%)\n",
        f"Light field `{lf}`, cache 160 MB, traces at aperture 1.5, 250 frames at 25 fps, "
        "deterministic page budgets. Worst is usually the cold first frame.\n",
        "| trace | budget | " + " | ".join(names) + " | best |",
        "|---|---|" + "---|" * len(names) + "---|"]
for kind in kinds:
    for b in budgets:
        d = json.load(open(f"{out}/{kind}-{b}/summary.json"))
        by = {s["name"] if "name" in s else s["strategy"]: s for s in d["strategies"]}
        cells = [f"{100*by[n]['mean_degradation']:.1f} / {100*by[n]['worst_degradation']:.1f}" for n in names]
        best = min(names, key=lambda n: by[n]["mean_degradation"])
        rows.append(f"| {kind} | {b} | " + " | ".join(cells) + f" | {best} |")
open(f"{out}/strategies.md", "w").write("\n".join(rows) + "\n")
print("\n".join(rows))
PY
