#!/usr/bin/env bash
# The LAMMPS peer comparison on the Sibeaud impact, one core each, interleaved.
#
#   scripts/peer-lammps.sh PEER_DIR [OUT_DIR] [ROUNDS]
#
# PEER_DIR is the LAMMPS MACHDYN harness: a folder with setup.sh (installs the PyPI
# `lammps` wheel, which ships MACHDYN, into a private venv, and Debian's libmpich12),
# run.sh and in.hvi_ulsph (updated-Lagrangian SPH, the Sibeaud sphere on a 2 mm plate at
# lattice spacing l0). Anyone can rebuild such a peer with `pip install lammps` in a venv.
#
# Each round runs the peer (in.hvi_ulsph, l0 = 0.5 mm, to 16 us) and then this project's
# `sibeaud-sph` at its coarse preset (0.5 mm) on one thread to the same 16 us after
# contact, back to back; ROUNDS (default 2) interleaves them. The peer's final particles
# are measured by this project's own metric code (`coupler peer-metrics`), so both
# columns of errors use one set of definitions. Writes OUT_DIR/peer-comparison.md
# (default runs/peer-lammps-<date>) and prints it.
set -euo pipefail
peer=$(cd "${1:?usage: scripts/peer-lammps.sh PEER_DIR [OUT_DIR] [ROUNDS]}" && pwd)
root=$(cd "$(dirname "$0")/.." && pwd)
out=${2:-$root/runs/peer-lammps-$(date -u +%Y%m%dT%H%M%SZ)}
rounds=${3:-2}
if [ -e "$out" ] && [ -n "$(ls -A "$out" 2>/dev/null)" ]; then
  echo "error: $out is not empty; give a new OUT_DIR" >&2
  exit 2
fi
mkdir -p "$out"
out=$(cd "$out" && pwd)

"$peer/setup.sh"
cargo build --release --bin coupler --manifest-path "$root/Cargo.toml"
coupler=$root/target/release/coupler
case_file=$root/cases/sibeaud-sph.toml
export OMP_NUM_THREADS=1

for round in $(seq 1 "$rounds"); do
  echo "round $round/$rounds: LAMMPS ULSPH, 1 core" >&2
  start=$(date +%s.%N)
  "$peer/run.sh" in.hvi_ulsph -var l0 0.5e-3 -var tend 16e-6 \
    -var dumpfile "$out/peer-$round.dump" >"$out/peer-$round.txt"
  end=$(date +%s.%N)
  echo "wall_start_end $start $end" >>"$out/peer-$round.txt"
  "$coupler" peer-metrics "$case_file" "$out/peer-$round.dump" --resolution coarse \
    --json "$out/peer-$round.json" >"$out/peer-$round-metrics.txt"

  echo "round $round/$rounds: hvi-cosim sibeaud-sph coarse, 1 thread" >&2
  "$coupler" run "$case_file" --resolution coarse --threads 1 --quiet \
    --set time.end=16e-6 --out "$out/ours-$round" >"$out/ours-$round.txt"
done

python3 - "$out" "$rounds" <<'PY'
import json, re, sys, pathlib
out, rounds = pathlib.Path(sys.argv[1]), int(sys.argv[2])
names = ["debris_cloud_length_mm", "debris_cloud_front_velocity_km_s",
         "debris_cloud_max_diameter_mm", "crater_diameter_mm"]
rows, rates = [], {"peer": [], "ours": []}
def cells(m):
    return [f"{m['metrics'].get(n, float('nan')):.2f} ({m['error_pct'].get(n, float('nan')):+.1f} %)"
            for n in names]
for r in range(1, rounds + 1):
    text = (out / f"peer-{r}.txt").read_text()
    loop = re.search(r"Loop time of ([\d.eE+-]+) on \d+ procs for (\d+) steps with (\d+) atoms", text)
    start, end = re.search(r"wall_start_end ([\d.]+) ([\d.]+)", text).groups()
    wall = float(end) - float(start)
    seconds, steps, atoms = float(loop.group(1)), int(loop.group(2)), int(loop.group(3))
    rate = atoms * steps / seconds
    rates["peer"].append(rate)
    m = json.loads((out / f"peer-{r}.json").read_text())
    rows.append(["LAMMPS ULSPH", r, atoms, steps, f"{seconds:.1f}", f"{wall:.1f}", f"{rate:.3e}"] + cells(m))
    m = json.loads((out / f"ours-{r}" / "metrics.json").read_text())
    d = m["diagnostics"]
    rate = d["particle_steps"] / m["wall_s"]
    rates["ours"].append(rate)
    rows.append(["hvi-cosim sibeaud-sph", r, m["particles"], m["steps"], "-",
                 f"{m['wall_s']:.1f}", f"{rate:.3e}"] + cells(m))
head = ["code", "round", "particles", "steps", "loop s", "wall s", "particle-steps/s"] + \
       ["L mm (err)", "V km/s (err)", "D mm (err)", "hole mm (err)"]
lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
ratio = [o / p for o, p in zip(rates["ours"], rates["peer"])]
lines.append("")
lines.append("Rate ratio hvi-cosim / LAMMPS per round (particle-steps/s, wall time of the whole "
             "run for ours, LAMMPS's loop time for the peer): " + ", ".join(f"{x:.2f}" for x in ratio))
lines.append("Errors are against the Sibeaud experiment (docs/reference.md); the peer's are "
             "measured on its final dump by `coupler peer-metrics` (full plate, symmetry share 1).")
text = "\n".join(lines) + "\n"
(out / "peer-comparison.md").write_text(text)
print(text)
PY
