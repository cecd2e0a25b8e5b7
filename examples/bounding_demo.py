"""Symmetric bounding gait of Scout II (seed 003: Liu & Poulakakis, Table I).

Finds a passive periodic bounding gait of the sagittal model with massless springy
legs at 1 m/s, prints it (section state, touchdown and liftoff angles and their
symmetry, period, energy, eigenvalues of the return map, |det DP|, the symmetry
residual of eq. 16), then

- simulates three strides and writes a figure of the state over time with a line at
  every touchdown and liftoff (like Fig. 3 of the seed) to ``<out>/bounding_gait.png``,
  and an animation of the first stride, the model's stick figure at half speed
  (12 frames per second), to ``<out>/bounding_gait.gif``;
- closes the loop with the touchdown policy (32)-(33) of the seed,
  ``gamma_p_td = -gamma_a_lo``, ``gamma_a_td = gamma_a_bar + c (gamma_p_lo_bar - gamma_p_lo)``,
  and checks the analytical result |det DP| = |c| (eq. 34).

Run::

    python examples/bounding_demo.py --out out
"""
import argparse
import os
import time

import numpy as np

import stridemap as sm
from stridemap.plotting import plot_trajectory

UNITS = {"y": "m", "theta": "rad", "xd": "m/s", "yd": "m/s", "thetad": "rad/s",
         "mass": "kg", "inertia": "kg m^2", "hip_to_com": "m", "leg_length": "m", "stiffness": "N/m",
         "gravity": "m/s^2"}


def _eigs(ev):
    return ", ".join(f"{e.real:+.4f}{e.imag:+.4f}j (|.|={abs(e):.4f})" if abs(e.imag) > 1e-9
                     else f"{e.real:+.4f} (|.|={abs(e):.4f})" for e in ev)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out", help="output directory of the figure (default: ./out)")
    ap.add_argument("--speed", type=float, default=1.0, help="forward speed xd at touchdown, m/s (default 1.0)")
    ap.add_argument("--touchdown", type=float, nargs=2, default=(0.20, 0.2033), metavar=("GAMMA_A", "GAMMA_P"),
                    help="touchdown angles of the anterior and posterior legs, rad (default 0.20 0.2033)")
    ap.add_argument("--strides", type=int, default=3, help="strides in the figure (default 3)")
    ap.add_argument("--c", type=float, default=0.5, help="gain c of the touchdown policy (33) (default 0.5)")
    args = ap.parse_args(argv)
    t_start = time.perf_counter()

    model = sm.models.Bounding()
    params = sm.models.parameters(model)
    print("Scout II bounding model (seed 003, Table I): "
          + ", ".join(f"{k} = {v:g} {UNITS[k]}" for k, v in params.items()))
    gait = sm.find_gait(model, forward_speed=args.speed, touchdown=tuple(args.touchdown))
    P = gait.return_map

    print(f"\nPassive bounding gait, section at anterior touchdown (seed eqs 12-15), P(z) = z to {gait.residual:.1e}")
    print("  z =")
    for name, value in zip(P.coordinates, gait.z):
        print(f"    {name:<7s} = {value:+.6f} {UNITS.get(name, '')}")
    ga_td, gp_td = gait.touchdown
    ga_lo, gp_lo = gait.liftoff
    print(f"  touchdown angles: gamma_a_td = {ga_td:+.6f} rad, gamma_p_td = {gp_td:+.6f} rad")
    print(f"  liftoff angles:   gamma_a_lo = {ga_lo:+.6f} rad, gamma_p_lo = {gp_lo:+.6f} rad")
    print(f"  symmetry (seed II-D): gamma_p_td + gamma_a_lo = {gp_td + ga_lo:+.1e} rad, "
          f"gamma_a_td + gamma_p_lo = {ga_td + gp_lo:+.1e} rad")
    print(f"  phases: {' -> '.join(gait.phases)}")
    print(f"  stride period T = {gait.period:.6f} s, total energy E = {gait.energy:.4f} J")
    print(f"  eigenvalues of DP: {_eigs(gait.eigenvalues)}")
    print(f"  spectral radius = {gait.spectral_radius:.4f}")
    print(f"  |det DP| = {gait.abs_det:.2e}  (fixed touchdown angles: P maps onto the 4-D touchdown surface "
          f"y + L sin(theta) = l0 cos(gamma_a), so DP is singular)")
    print(f"  symmetry residual of eq (16), max |G F_sp F_f F_sa(z) - z| = {gait.symmetry_residual:.1e}")

    # Closed loop with the touchdown policy (32)-(33): |det DP| = |c| (eq. 34).
    policy = sm.policies.SymmetricTouchdown(gait, args.c)
    Pc = sm.ReturnMap(model, policy)
    z1, A = Pc.jacobian(gait.z)
    st = sm.stability(A)
    print(f"\nClosed loop under {policy!r} (seed eqs 32-33), about the gait:")
    print(f"  max |P(z) - z| = {np.max(np.abs(z1 - gait.z)):.1e} (the gait is a fixed point of the closed loop)")
    print(f"  |det DP| = {st.abs_determinant:.6f}  vs  |c| = {abs(args.c):.6f}  (eq 34; "
          f"difference {abs(st.abs_determinant - abs(args.c)):.1e})")
    print(f"  eigenvalues of DP: {_eigs(st.eigenvalues)}")
    verdict = "< 1" if st.spectral_radius < 1 else ">= 1: |det DP| < 1 (eq 17) is necessary, not sufficient"
    print(f"  spectral radius = {st.spectral_radius:.4f} ({verdict})")

    # Figure like Fig. 3: the state over the strides, with the events.
    traj = P.simulate(gait.z, args.strides)
    import matplotlib.pyplot as plt
    fig = plot_trajectory(traj, title=f"Scout II passive bounding gait at {args.speed:g} m/s, "
                                      f"{args.strides} strides from anterior touchdown")
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "bounding_gait.png")
    fig.savefig(path, dpi=130)
    plt.close(fig)
    print(f"\nFigure of {args.strides} strides written to {path}")
    # The stick figure (from the model's traits) through the first stride, at half speed.
    first = P.simulate(gait.z, 1, dense_dt=5e-3)
    anim = sm.plotting.animate(first, model, fps=12, speed=0.5, title="Scout II bounding, half speed")
    gif = sm.plotting.save_animation(anim, os.path.join(args.out, "bounding_gait.gif"), dpi=60)
    print(f"Animation of one stride ({len(anim.frame_times)} frames) written to {gif}")
    print(f"(done in {time.perf_counter() - t_start:.2f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
