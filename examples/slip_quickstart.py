"""Quick start: a periodic running gait of the spring-loaded inverted pendulum (SLIP).

Finds the passive gait at 3 m/s with a fixed touchdown angle of 0.3 rad (80 kg,
20 kN/m, 1 m leg), prints it and the eigenvalues of its return map on the apex
section, and plots three strides to ``<out>/slip_gait.png``.

Run::

    python examples/slip_quickstart.py --out out
"""
import argparse
import os


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out", help="output directory of the figure (default: ./out)")
    args = ap.parse_args(argv)

    # --- the quick start -------------------------------------------------------
    import stridemap as sm
    from stridemap.plotting import plot_trajectory

    gait = sm.find_gait(sm.models.SLIP(), forward_speed=3.0, touchdown=0.3)
    print(gait)
    print("apex state z = (y, xd):", gait.z, "(m, m/s)")
    print("eigenvalues of DP:", gait.eigenvalues)
    traj = gait.return_map.simulate(gait.z, strides=3)
    fig = plot_trajectory(traj, title="SLIP running gait, 3 strides from apex")
    # ---------------------------------------------------------------------------

    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "slip_gait.png")
    fig.savefig(path, dpi=130)
    print("figure written to", path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
