"""Training curves of MAPPO and MAGI (as `wonder train-mappo` / `train-magi` write them), like the
paper's fig:Stage23_Curve: the mean return per update and the rollouts' mean final J, each with a
running mean over 4 updates, and the policy's entropy. Four, because the rollouts of update u (from 0)
take train scenes 4u .. 4u + 3 (mod 16): four consecutive updates see the 16 scenes once each, so the
running mean compares like with like (one update alone mostly shows which scenes it drew).
usage: python3 curves.py MAPPO_CURVE MAGI_CURVE [--svg FILE]
Prints a summary per curve (first and last 4 updates) and, with --svg, draws three panels in plain
SVG (no plotting library in the project's dependencies)."""
import csv, math, sys

args = sys.argv[1:]
svg = None
if "--svg" in args:
    i = args.index("--svg")
    svg = args[i + 1]
    del args[i:i + 2]
if len(args) != 2:
    sys.exit(__doc__)
curves = {}
for name, path in zip(("MAPPO", "MAGI"), args):
    curves[name] = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(open(path))]

def mean(v):
    return sum(v) / len(v)

def running(v, n=4):
    return [mean(v[max(0, i - n + 1):i + 1]) for i in range(len(v))]

columns = ("mean_return", "final_J", "entropy", "clipped_fraction")
print("| curve | updates | " + " | ".join(f"{c} (first 4 / last 4)" for c in columns) + " |")
print("|---|---|" + "---|" * len(columns))
for name, rows in curves.items():
    cells = []
    for c in columns:
        v = [r[c] for r in rows]
        cells.append(f"{mean(v[:4]):.4f} / {mean(v[-4:]):.4f}")
    print(f"| {name} | {len(rows)} | " + " | ".join(cells) + " |")

def draw(path):
    panels = [("mean return per decision state", "mean_return"),
              ("rollouts' mean final J", "final_J"),
              ("policy entropy (nats)", "entropy")]
    w, h, pad = 320, 240, 48
    colours = {"MAPPO": "#1f77b4", "MAGI": "#d62728"}
    n = max(len(rows) for rows in curves.values())
    x_of = lambda u: pad + (u - 1) / max(1, n - 1) * (w - 2 * pad)
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{len(panels) * w}" height="{h + 30}" '
           'font-family="sans-serif" font-size="11">']
    for p, (title, col) in enumerate(panels):
        ox = p * w
        vals = [r[col] for rows in curves.values() for r in rows]
        y0, y1 = min(vals), max(vals)
        if y1 - y0 < 1e-12:
            y1 = y0 + 1.0
        y_of = lambda v: h - pad + (pad - (h - pad)) * (v - y0) / (y1 - y0)
        out.append(f'<text x="{ox + w / 2}" y="16" text-anchor="middle">{title}</text>')
        out.append(f'<line x1="{ox + pad}" y1="{h - pad}" x2="{ox + w - pad}" y2="{h - pad}" stroke="black"/>')
        out.append(f'<line x1="{ox + pad}" y1="{pad}" x2="{ox + pad}" y2="{h - pad}" stroke="black"/>')
        for u in (1, (n + 1) // 2, n):
            out.append(f'<text x="{ox + x_of(u):.1f}" y="{h - pad + 14}" text-anchor="middle">{u}</text>')
        for v in (y0, (y0 + y1) / 2, y1):
            out.append(f'<text x="{ox + pad - 4}" y="{y_of(v) + 4:.1f}" text-anchor="end">{v:.3g}</text>')
        out.append(f'<text x="{ox + w / 2}" y="{h - pad + 30}" text-anchor="middle">PPO update</text>')
        for k, (name, rows) in enumerate(curves.items()):
            c = colours[name]
            raw = [r[col] for r in rows]
            for i, v in enumerate(raw):  # each update, faint
                out.append(f'<circle cx="{ox + x_of(i + 1):.1f}" cy="{y_of(v):.1f}" r="1.8" fill="{c}" opacity="0.35"/>')
            smooth = running(raw) if col != "entropy" else raw
            d = " ".join(f"{'M' if i == 0 else 'L'}{ox + x_of(i + 1):.1f},{y_of(v):.1f}" for i, v in enumerate(smooth))
            out.append(f'<path d="{d}" fill="none" stroke="{c}"/>')
            if p == 0:
                out.append(f'<text x="{pad + 8}" y="{h + 10 + 12 * k}" fill="{c}">{name} (line: running mean of 4 updates)</text>')
    out.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")

if svg:
    draw(svg)
