"""The README's table of the sweep, from sweep.json: each case's span and its whole-block
estimates with their 95 % block-bootstrap intervals (`analysis::bootstrap`), in order of θ.
    python3 docs/results/reduced_sweep/table.py docs/results/reduced_sweep/sweep.json > table.md
"""
import json, math, os, re, sys

# Table 2's θ per case, as the scenes were written from it.
sys.dont_write_bytecode = True  # leave no __pycache__ in the repository
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "pressure_drive"))
from make_scenes import TABLE_2

TABLE2 = {case: theta for case, theta, _ in TABLE_2}


def number(x):
    """Three significant figures, thousands with a comma."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    if abs(x) >= 1000:
        return f"{x:,.0f}"
    return f"{x:.3g}"


def value(u):
    return "–" if u is None else f"{number(u['estimate'])} [{number(u['low'])}, {number(u['high'])}]"


runs = json.load(open(sys.argv[1]))["runs"]
runs.sort(key=lambda r: r["theta"])
cases = [re.search(r"pressure_case_(\w+)\.h5", r["file"]).group(1) for r in runs]
head = "| | " + " | ".join(f"case {c.replace('A', '-A').replace('B', '-B')} (Table 2: θ = {TABLE2[c]})" for c in cases) + " |"
print(head)
print("|---" * (len(runs) + 1) + "|")


def span(r):
    f, b = r["friction"], r["uncertainty"]["blocks"]
    kind = "stationary" if f["stationary"] else "second half (not stationary" + ("; short blocks)" if b["short_blocks"] else ")")
    return f"{f['from']:.2f}–{r['record_end']:.2f}, {kind}"


HERE = os.path.dirname(os.path.abspath(__file__))


def scene_numbers(case):
    """The case's fixed G (m/s²), h and d (m), ρ_f and ρ_s (kg/m³), from its scene."""
    scene = open(os.path.join(HERE, "..", "pressure_drive", f"case{case}.ron")).read()
    grab = lambda pattern: float(re.search(pattern, scene).group(1))
    return (grab(r"PressureGradient\(([0-9.e-]+)\)"), grab(r"lz: ([0-9.e-]+)"), grab(r"diameter: ([0-9.e-]+)"),
            grab(r"Fluid\(density: ([0-9.e-]+)"), grab(r"Grains\(diameter: [0-9.e-]+, density: ([0-9.e-]+)"))


def theta_drive(r, case):
    """θ of the drive alone, G (h − z_b) (Eq. 6): what θ at the bed surface becomes once U stops
    drifting. Reports written before `analyze` gave it are computed here from their case's
    scene and their z_b, as `analyze` does."""
    f = r["friction"]
    if f.get("theta_drive") is not None:
        return number(f["theta_drive"])
    g, h, d, rho_f, rho_s = scene_numbers(case)
    return number(rho_f * g * (h - f["bed_surface"]) / ((rho_s - rho_f) * 9.81 * d))


def momentum_share(r, case):
    """The stationarity rule's condition 4 over the span, |ΔU/T| / G, from the span's u* at the
    bed surface: u*² = G (h − z_b) − h ΔU/T under the case's fixed G."""
    f = r["friction"]
    g, h, *_ = scene_numbers(case)
    return f"{100 * abs(g * (h - f['bed_surface']) - f['u_star_bed'] ** 2) / (h * g):.1f} %"


rows = [
    ("span (s)", lambda r, c: span(r)),
    ("θ at the bed surface", lambda r, c: value(r["friction"]["theta_bed_interval"])),
    ("θ of the drive alone, G (h − z_b)", theta_drive),
    ("the column's change of momentum over the span, \\|ΔU/T\\| / G (rule: ≤ 5 %)", momentum_share),
    ("mean activity (grains)", lambda r, c: value(r["uncertainty"]["mean_activity"])),
    ("Gamma k", lambda r, c: value(r["uncertainty"]["gamma_k"])),
    ("Gamma β", lambda r, c: value(r["uncertainty"]["gamma_beta"])),
    ("negative-binomial r", lambda r, c: value(r["uncertainty"]["negative_binomial_r"])),
    ("crossings per second", lambda r, c: value(r["uncertainty"]["crossing_rate"])),
    ("D0", lambda r, c: value(r["uncertainty"]["d0"])),
    ("mean jump length (d)", lambda r, c: value(r["uncertainty"]["mean_jump_length"])),
]
for name, cell in rows:
    print(f"| {name} | " + " | ".join(cell(r, c) for r, c in zip(runs, cases)) + " |")
