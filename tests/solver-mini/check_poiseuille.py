#!/usr/bin/env python3
"""check_poiseuille.py PREFIX NX NY NZ F TAU TOL: compares an lbm-mini --dump-fields of plane Poiseuille
flow (force F along y, no-slip walls at xmin/xmax, y and z periodic) with the analytic parabola
u_y(x) = F/(2 nu) (x - 1/2)(NX + 1/2 - x), nu = (tau - 1/2)/3, rho = 1; fails if the max error relative
to u_max exceeds TOL."""
import array
import sys


def main():
    prefix = sys.argv[1]
    nx, ny, nz = (int(v) for v in sys.argv[2:5])
    force, tau, tol = (float(v) for v in sys.argv[5:8])
    rho = array.array("d")
    u = array.array("d")
    with open(prefix + ".rho", "rb") as f:
        rho.frombytes(f.read())
    with open(prefix + ".u", "rb") as f:
        u.frombytes(f.read())
    if sys.byteorder != "little":
        rho.byteswap()
        u.byteswap()
    n = nx * ny * nz
    if len(rho) != n or len(u) != 3 * n:
        sys.exit(f"dump sizes {len(rho)}, {len(u)} do not match {nx}x{ny}x{nz}")
    nu = (tau - 0.5) / 3.0
    umax = force / (2 * nu) * (nx / 2.0) ** 2
    err = cross = drho = 0.0
    for z in range(nz):
        for y in range(ny):
            for x in range(1, nx + 1):
                g = (x - 1) + nx * (y + ny * z)
                exact = force / (2 * nu) * (x - 0.5) * (nx + 0.5 - x)
                err = max(err, abs(u[3 * g + 1] - exact) / umax)
                cross = max(cross, abs(u[3 * g]), abs(u[3 * g + 2]))
                drho = max(drho, abs(rho[g] - 1.0))
    print(f"plane Poiseuille {nx}x{ny}x{nz}: max |u_y - exact| / u_max = {err:.3e}, "
          f"max |u_x|,|u_z| = {cross:.1e}, max |rho - 1| = {drho:.1e}")
    if err > tol:
        sys.exit(f"error {err:.3e} above {tol:.1e}")


if __name__ == "__main__":
    main()
