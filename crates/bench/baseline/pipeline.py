# Copied unchanged (apart from these two comment lines) from the workplace's ../shared/baseline/pipeline.py,
# the NumPy/SciPy baseline named in issue 19; timed against aeroid by ../paired_timing.py.
"""Reference pipeline in NumPy/SciPy: what a flight-test engineer would script instead.

Nonlinear longitudinal 3-DOF airframe + FBW-like law + first-order actuator,
RK4 at 100 Hz, frequency-sweep excitation injected at the elevator command,
sensor noise, equation-error least squares for the Z and M equations.
Used only to (a) sanity-check that Table 1's trends are reproducible and
(b) time the same work against the project.
"""
import sys, time, json
import numpy as np

G = 9.80665
AC = dict(m=65000.0, S=122.6, c=4.19, Iyy=8.0e6, rho=0.909,
          CL0=1.0, CLa=5.83, CLde=0.26, CD0=0.025, k=0.045,
          Cm0=0.0, Cma=-0.466, Cmq=-45.0, Cmad=-10.0, Cmde=-1.14)
V0 = 90.0

def aero(x, de, ac=AC):
    V, a, q, th = x
    qb = 0.5 * ac['rho'] * V * V
    CL = ac['CL0'] + ac['CLa'] * a + ac['CLde'] * de
    CD = ac['CD0'] + ac['k'] * CL * CL
    return qb, CL, CD

def f(x, de, T, ac=AC):
    V, a, q, th = x
    qb, CL, CD = aero(x, de, ac)
    L = qb * ac['S'] * CL; D = qb * ac['S'] * CD
    m = ac['m']
    Vd = (T * np.cos(a) - D - m * G * np.sin(th - a)) / m
    ad = (-T * np.sin(a) - L + m * G * np.cos(th - a)) / (m * V) + q
    Cm = ac['Cm0'] + ac['Cma'] * a + ac['Cmq'] * q * ac['c'] / (2 * V) + ac['Cmde'] * de \
        + ac['Cmad'] * ad * ac['c'] / (2 * V)
    qd = qb * ac['S'] * ac['c'] * Cm / ac['Iyy']
    return np.array([Vd, ad, qd, q]), L, D

def trim(ac=AC, V=V0):
    # level flight: solve alpha, de, T with gamma = 0 (Cm0 set so trim is near 0 de)
    from scipy.optimize import fsolve
    def res(z):
        a, de, T = z
        x = np.array([V, a, 0.0, a])
        d, _, _ = f(x, de, T, ac)
        return d[:3]
    a, de, T = fsolve(res, [0.05, 0.0, 5e4])
    return np.array([V, a, 0.0, a]), de, T

def sweep(t, w_start, w_end, amp, dur):
    # linear frequency sweep, phase = integral of w(t)
    tt = np.clip(t, 0, dur)
    ph = w_start * tt + 0.5 * (w_end - w_start) / dur * tt ** 2
    s = amp * np.sin(ph)
    s[t > dur] = 0.0
    return s

def simulate(exc_deg, dt, x0, de0, T0, gains=(1.2, 0.8, 0.5, 0.3)):
    Kq, Ka, Knz, Ki = gains
    global NZ0
    NZ0 = f(x0, de0, T0)[1] / (AC['m'] * G)
    n = len(exc_deg)
    x = x0.copy(); act = de0; integ = 0.0
    X = np.zeros((n, 4)); DE = np.zeros(n); AZ = np.zeros(n); AX = np.zeros(n)
    tau = 0.05
    for k in range(n):
        # FBW law: pitch rate + alpha + Nz feedback with integral
        V, a, q, th = x
        dxs, L, D = f(x, act, T0)
        nz = L / (AC['m'] * G) - NZ0  # incremental load factor
        integ += Ki * nz * dt
        cmd = de0 + np.radians(exc_deg[k]) + (Kq * q + Ka * (a - x0[1]) + Knz * nz) + integ
        cmd = np.clip(cmd, np.radians(-30), np.radians(30))
        X[k] = x; DE[k] = act
        AZ[k] = -L / AC['m']; AX[k] = (T0 - D) / AC['m']
        # RK4 on airframe + actuator
        def fa(xx, aa):
            d, _, _ = f(xx, aa, T0)
            return d, (cmd - aa) / tau
        k1, a1 = fa(x, act)
        k2, a2 = fa(x + 0.5 * dt * k1, act + 0.5 * dt * a1)
        k3, a3 = fa(x + 0.5 * dt * k2, act + 0.5 * dt * a2)
        k4, a4 = fa(x + dt * k3, act + dt * a3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        act = act + dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
    return X, DE, AZ, AX

def linearize(x0, de0, T0):
    eps = 1e-6
    A = np.zeros((4, 4)); B = np.zeros(4)
    f0, _, _ = f(x0, de0, T0)
    for i in range(4):
        dx = np.zeros(4); dx[i] = eps
        A[:, i] = (f(x0 + dx, de0, T0)[0] - f(x0 - dx, de0, T0)[0]) / (2 * eps)
    B = (f(x0, de0 + eps, T0)[0] - f(x0, de0 - eps, T0)[0]) / (2 * eps)
    return A, B

def identify(t, X, DE, AZ, rng, noise=True):
    n = len(t)
    Xm = X.copy(); DEm = DE.copy(); AZm = AZ.copy()
    if noise:
        Xm[:, 0] += rng.normal(0, 0.1, n)
        Xm[:, 1] += rng.normal(0, np.radians(0.1), n)
        Xm[:, 2] += rng.normal(0, np.radians(0.05), n)
        Xm[:, 3] += rng.normal(0, np.radians(0.05), n)
        DEm += rng.normal(0, np.radians(0.05), n)
        AZm += rng.normal(0, 0.02, n)
    dt = t[1] - t[0]
    qd = np.gradient(Xm[:, 2], dt)
    ad = np.gradient(Xm[:, 1], dt)
    dV = Xm[:, 0] - Xm[0, 0]; da = Xm[:, 1] - Xm[0, 1]; dq = Xm[:, 2]; dde = DEm - DEm[0]
    H = np.column_stack([dV, da, dq, dde, np.ones(n)])
    thM = np.linalg.lstsq(H, qd, rcond=None)[0]
    Hz = np.column_stack([dV, da, dde, np.ones(n)])
    thZ = np.linalg.lstsq(Hz, ad - dq, rcond=None)[0]
    return dict(Z_alpha=thZ[1], Z_de=thZ[2], M_alpha=thM[1], M_q=thM[2], M_de=thM[3])

CASES = [(2.75, 0.15, 20, 50, 50), (1.50, 0.15, 20, 50, 50), (1.50, 0.15, 20, 30, 50),
         (2.75, 0.15, 20, 11, 23), (2.75, 0.15, 20, 1, 23), (2.75, 0.15, 20, 3, 23),
         (1.50, 0.15, 20, 3, 11), (1.50, 0.15, 20, 3, 6), (1.50, 0.15, 5, 50, 50),
         (0.50, 0.15, 20, 50, 50), (0.15, 0.50, 20, 50, 50), (0.20, 0.15, 20, 50, 50)]

def main():
    dt = 0.01
    x0, de0, T0 = trim()
    A, B = linearize(x0, de0, T0)
    ref = dict(Z_alpha=A[1, 1], Z_de=B[1], M_alpha=A[2, 1], M_q=A[2, 2], M_de=B[2])
    rng = np.random.default_rng(1)
    rows = []
    t0 = time.perf_counter()
    for (ws, we, amp, dur, tsim) in CASES:
        t = np.arange(0, tsim, dt)
        exc = sweep(t, ws, we, amp, dur)
        X, DE, AZ, AX = simulate(exc, dt, x0, de0, T0)
        est = identify(t, X, DE, AZ, rng)
        rows.append({k: 100 * (est[k] - ref[k]) / ref[k] for k in ref})
    el = time.perf_counter() - t0
    if '--json' in sys.argv:
        print(json.dumps(dict(ref=ref, rows=rows, seconds=el)))
    else:
        print('ref', {k: round(v, 4) for k, v in ref.items()})
        for c, r in zip(CASES, rows):
            print(c, ' '.join(f'{k}={v:+7.1f}' for k, v in r.items()))
        print(f'{len(CASES)} campaigns in {el:.3f} s')

if __name__ == '__main__':
    main()
