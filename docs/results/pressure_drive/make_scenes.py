"""Issue 14, part 2: writes the fixed-gradient scenes of all eight reduced cases (case<X>_spinup.ron
and case<X>.ron beside this file) from PAPER.md's Table 2, so that the eight differ only in what
the table says. Run from anywhere; `tests/paper_scenes.rs` checks what it wrote.

    python3 docs/results/pressure_drive/make_scenes.py

G = theta (s - 1) g d / (h - z_b) (Eq. 6 with u*^2 = G (h - z_b), the stress at the bed surface
z_b = 3.31 mm of the developed reduced bed). The spin-up holds the bulk velocity at which case 4's
calibration put theta = 0.06, U = 0.114 m/s, scaled by each case's u* against case 4's (the log
law: U is proportional to u* at a fixed roughness), so that every fixed-gradient run starts near
its balance.
"""
import math
import os

TABLE_2 = [("0A", 0.84, 1010), ("0B", 0.59, 1017), ("1", 0.12, 1080), ("2", 0.10, 1096),
           ("3", 0.08, 1121), ("4", 0.06, 1161), ("5", 0.04, 1241), ("6", 0.03, 1347)]
G_ACC, D, H, Z_B, RHO_F = 9.81, 8e-4, 0.04, 3.31e-3, 1000.0
U_CASE_4, THETA_4, RHO_4 = 0.114, 0.06, 1161
# The stationary span that ends a case (s): five times the rule's shortest (four windows of 1 s),
# so that the statistics rest on at least 20 s of stationary record.
SPAN = 20.0
# Cases that run with every grain awake (`quiescence: None`). Case 0-B's bed never slept (0.0-0.1 %
# of its grains asleep in each second of its first 12 s), and with nothing asleep quiescence's
# bookkeeping costs a fifth to a third of a step (0-B's 12 s state, `bedload bench --steps 4000
# --warm-up 4000 --threads 1`: 4.58-5.60 s against 3.79-4.19 s, runs paused). 0-A, at the higher
# theta, runs without it too. (0-B kept the setting it began with while that run lasted; its run
# files were lost on 2026-12-22 and it begins again without it.)
ALL_AWAKE = {"0A", "0B"}
QUIESCENCE = "Some(Quiescence(still_time: 2e-4, force_band: 0.3))"


def u_star(theta, rho_s):
    return math.sqrt(theta * (rho_s / RHO_F - 1.0) * G_ACC * D)


def scene(name, rho_s, placement, forcing, initial, duration, output, header, quiescence, until=""):
    return f"""{header}
Scene(
    name: "{name}",
    domain: Domain(lx: 0.04, ly: 0.019591836734693877, lz: 0.04),
    fluid: Fluid(density: 1000, kinematic_viscosity: 1.003e-6),
    material: Material(youngs_modulus: 2.5e7, poisson_ratio: 0.45, restitution: 0.01, friction: 0.6),
    grains: Grains(diameter: 8e-4, density: {rho_s}, placement: Run(path: "../../../runs/{placement}.h5")),
    bed: Bed(radius: 4e-4, layout: Grid(nx: 33, ny: 16)),
    flow: Flow(
        grid: FlowGrid(nx: 32, ny: 32, nz: 64),
        stretching: 2.0,
        forcing: {forcing},
        step: Fixed(7.28e-4),
        initial: File(path: "../../../runs/{initial}.h5"),
        statistics_from: 0.0,
        field_interval: 0.25,
        trajectories: Trajectories(grains: [0, 528, 1056, 1584, 2112, 2640, 3168, 3696, 4224, 4752], every: 1),
    ),
    forces: [Gravity, Drag],
    time: TimeStepping(dem_step: Fixed(1.82e-6), duration: {duration}{until}),
    contact: Contact(skin_fraction: 0.1, predict_velocity: true, quiescence: {quiescence}),
    output: Output(path: "../../../runs/{output}.h5", series_interval: 0.01, snapshot_interval: 0.1, checkpoint_interval: 0.5),
)
"""


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    for case, theta, rho_s in TABLE_2:
        u = u_star(theta, rho_s)
        g = u * u / (H - Z_B)
        u_spin = round(U_CASE_4 * u / u_star(THETA_4, RHO_4), 4)
        re_p = u * D / 1.003e-6
        spinup = f"pressure_case_{case}_spinup"
        quiescence = "None" if case in ALL_AWAKE else QUIESCENCE
        awake = " Every grain stays awake (quiescence: None; make_scenes.py says why)." if case in ALL_AWAKE else ""
        files = {
            f"case{case}_spinup.ron": scene(
                spinup, rho_s, "paper_reduced_bed", f"BulkVelocity({u_spin})", "paper_reduced_flow", 1.0, spinup,
                f"// Issue 14, part 2: reduced case {case} (rho_s = {rho_s} kg/m^3) brought to U = {u_spin} m/s for 1 s, from the\n"
                f"// poured bed and the developed unladen flow: case 4's calibrated 0.114 m/s times this case's u* over case 4's.\n"
                f"// case{case}.ron continues it at a fixed gradient.{awake} Written by make_scenes.py; see README.md.", quiescence),
            f"case{case}.ron": scene(
                f"pressure_case_{case}", rho_s, spinup, f"PressureGradient({g:.4g})", spinup, 120.0, f"pressure_case_{case}",
                f"// Issue 14, part 2: reduced case {case} driven by a fixed mean pressure gradient G = theta (s - 1) g d / (h - z_b) =\n"
                f"// {theta} * {rho_s / RHO_F - 1:.3f} * 9.81 * 8e-4 / (0.04 - 0.00331) = {g:.4g} m/s^2 (Table 2, Eq. 6, the stress at the bed\n"
                f"// surface z_b = 3.31 mm): u* = {u:.4g} m/s, Re_p* = {re_p:.3g}. From case{case}_spinup.ron; checkpoints every 0.5 s;\n"
                f"// runs until its transport is stationary over {SPAN} s (at most 120 s; resume as often as needed).\n"
                f"//{awake} Written by make_scenes.py; see README.md.", quiescence,
                f", until_stationary: Some(UntilStationary(span: {SPAN}))"),
        }
        for file, text in files.items():
            with open(os.path.join(here, file), "w") as out:
                out.write(text)


if __name__ == "__main__":
    main()
