#!/usr/bin/env python3
"""Dakota analysis driver for the NIST StRD and Moré–Garbow–Hillstrom decks of scripts/nist-decks.

Usage (as Dakota runs it): nist-driver.py PARAMS RESULTS, in a directory holding case.json.
Reads the variables from the standard-format parameters file, writes one residual per line
(shortest round-trip repr), and appends the variables to calls.log (one JSON line per run), which
scripts/nist-table counts. Standard library only.

Results rules it obeys (docs/dakota-protocol.md §3.1): values that are subnormal are
written as 0 (Dakota 6.24 aborts on them), arithmetic errors give nan (NL2SOL and the built-in
solver treat a non-finite residual as a failed evaluation and shorten the step).
"""
import json
import math
import sys

TINY = 2.2250738585072014e-308  # smallest normal double


def read_params(path):
    with open(path) as f:
        lines = [l.split() for l in f if l.strip()]
    n = int(lines[0][0])
    x = [float(lines[1 + i][0]) for i in range(n)]
    m = int(lines[1 + n][0])
    return x, m


# ---------------------------------------------------------------- NIST StRD models
def nist_model(name, b, xs):
    x = xs[0]
    e = math.exp
    if name in ("Misra1a", "BoxBOD"):
        return b[0] * (1 - e(-b[1] * x))
    if name in ("Chwirut1", "Chwirut2"):
        return e(-b[0] * x) / (b[1] + b[2] * x)
    if name.startswith("Lanczos"):
        return b[0] * e(-b[1] * x) + b[2] * e(-b[3] * x) + b[4] * e(-b[5] * x)
    if name.startswith("Gauss"):
        return (b[0] * e(-b[1] * x) + b[2] * e(-((x - b[3]) ** 2) / b[4] ** 2)
                + b[5] * e(-((x - b[6]) ** 2) / b[7] ** 2))
    if name == "DanWood":
        return b[0] * x ** b[1]
    if name == "Misra1b":
        return b[0] * (1 - (1 + b[1] * x / 2) ** -2)
    if name == "Kirby2":
        return (b[0] + b[1] * x + b[2] * x * x) / (1 + b[3] * x + b[4] * x * x)
    if name in ("Hahn1", "Thurber"):
        return ((b[0] + b[1] * x + b[2] * x ** 2 + b[3] * x ** 3)
                / (1 + b[4] * x + b[5] * x ** 2 + b[6] * x ** 3))
    if name == "Nelson":
        return b[0] - b[1] * x * e(-b[2] * xs[1])
    if name == "MGH17":
        return b[0] + b[1] * e(-x * b[3]) + b[2] * e(-x * b[4])
    if name == "Misra1c":
        return b[0] * (1 - (1 + 2 * b[1] * x) ** -0.5)
    if name == "Misra1d":
        return b[0] * b[1] * x / (1 + b[1] * x)
    if name == "Roszman1":
        return b[0] - b[1] * x - math.atan(b[2] / (x - b[3])) / math.pi
    if name == "ENSO":
        w = 2 * math.pi * x
        return (b[0] + b[1] * math.cos(w / 12) + b[2] * math.sin(w / 12)
                + b[4] * math.cos(w / b[3]) + b[5] * math.sin(w / b[3])
                + b[7] * math.cos(w / b[6]) + b[8] * math.sin(w / b[6]))
    if name == "MGH09":
        return b[0] * (x * x + x * b[1]) / (x * x + x * b[2] + b[3])
    if name == "Rat42":
        return b[0] / (1 + e(b[1] - b[2] * x))
    if name == "MGH10":
        return b[0] * e(b[1] / (x + b[2]))
    if name == "Eckerle4":
        return (b[0] / b[1]) * e(-0.5 * ((x - b[2]) / b[1]) ** 2)
    if name == "Rat43":
        return b[0] / (1 + e(b[1] - b[2] * x)) ** (1 / b[3])
    if name == "Bennett5":
        return b[0] * (b[1] + x) ** (-1 / b[2])
    raise KeyError("no model for " + name)


def nist_residuals(case, b):
    out = []
    for row in case["rows"]:
        y = math.log(row[0]) if case["name"] == "Nelson" else row[0]
        out.append(y - nist_model(case["name"], b, row[1:]))
    return out


# ---------------------------------------------------------------- MGH functions
BARD_Y = [0.14, 0.18, 0.22, 0.25, 0.29, 0.32, 0.35, 0.39, 0.37, 0.58, 0.73, 0.96, 1.34, 2.10, 4.39]
GAUSS_Y = [0.0009, 0.0044, 0.0175, 0.0540, 0.1295, 0.2420, 0.3521, 0.3989, 0.3521, 0.2420,
           0.1295, 0.0540, 0.0175, 0.0044, 0.0009]
MEYER_Y = [34780.0, 28610.0, 23650.0, 19630.0, 16370.0, 13720.0, 11540.0, 9744.0, 8261.0,
           7030.0, 6005.0, 5147.0, 4427.0, 3820.0, 3307.0, 2872.0]
KOWALIK_Y = [0.1957, 0.1947, 0.1735, 0.1600, 0.0844, 0.0627, 0.0456, 0.0342, 0.0323, 0.0235,
             0.0246]
KOWALIK_U = [4.0, 2.0, 1.0, 0.5, 0.25, 0.167, 0.125, 0.1, 0.0833, 0.0714, 0.0625]
OSBORNE1_Y = [0.844, 0.908, 0.932, 0.936, 0.925, 0.908, 0.881, 0.850, 0.818, 0.784, 0.751,
              0.718, 0.685, 0.658, 0.628, 0.603, 0.580, 0.558, 0.538, 0.522, 0.506, 0.490,
              0.478, 0.467, 0.457, 0.448, 0.438, 0.431, 0.424, 0.420, 0.414, 0.411, 0.406]
OSBORNE2_Y = [1.366, 1.191, 1.112, 1.013, 0.991, 0.885, 0.831, 0.847, 0.786, 0.725, 0.746,
              0.679, 0.608, 0.655, 0.616, 0.606, 0.602, 0.626, 0.651, 0.724, 0.649, 0.649,
              0.694, 0.644, 0.624, 0.661, 0.612, 0.558, 0.533, 0.495, 0.500, 0.423, 0.395,
              0.375, 0.372, 0.391, 0.396, 0.405, 0.428, 0.429, 0.523, 0.562, 0.607, 0.653,
              0.672, 0.708, 0.633, 0.668, 0.645, 0.632, 0.591, 0.559, 0.597, 0.625, 0.739,
              0.710, 0.729, 0.720, 0.636, 0.581, 0.428, 0.292, 0.162, 0.098, 0.054]


def powell_singular(x):
    return [x[0] + 10 * x[1], math.sqrt(5) * (x[2] - x[3]), (x[1] - 2 * x[2]) ** 2,
            math.sqrt(10) * (x[0] - x[3]) ** 2]


def mgh(fid, x, m):
    e = math.exp
    n = len(x)
    if fid == 1:
        return [10 * (x[1] - x[0] ** 2), 1 - x[0]]
    if fid == 2:
        return [-13 + x[0] + ((5 - x[1]) * x[1] - 2) * x[1],
                -29 + x[0] + ((x[1] + 1) * x[1] - 14) * x[1]]
    if fid == 3:
        return [1e4 * x[0] * x[1] - 1, e(-x[0]) + e(-x[1]) - 1.0001]
    if fid == 4:
        return [x[0] - 1e6, x[1] - 2e-6, x[0] * x[1] - 2]
    if fid == 5:
        return [y - x[0] * (1 - x[1] ** (i + 1)) for i, y in enumerate([1.5, 2.25, 2.625])]
    if fid == 6:
        return [2 + 2 * k - (e(k * x[0]) + e(k * x[1])) for k in range(1, m + 1)]
    if fid == 7:
        tpi = 2 * math.pi
        if x[0] > 0:
            th = math.atan(x[1] / x[0]) / tpi
        elif x[0] < 0:
            th = math.atan(x[1] / x[0]) / tpi + 0.5
        else:
            th = math.copysign(0.25, x[1])
        return [10 * (x[2] - 10 * th), 10 * (math.hypot(x[0], x[1]) - 1), x[2]]
    if fid == 8:
        out = []
        for i in range(15):
            u, v = i + 1.0, 15.0 - i
            out.append(BARD_Y[i] - (x[0] + u / (v * x[1] + min(u, v) * x[2])))
        return out
    if fid == 9:
        return [x[0] * e(-x[1] * ((7 - i) / 2 - x[2]) ** 2 / 2) - GAUSS_Y[i] for i in range(15)]
    if fid == 10:
        return [x[0] * e(x[1] / (45 + 5 * (i + 1) + x[2])) - MEYER_Y[i] for i in range(16)]
    if fid == 11:
        out = []
        for i in range(m):
            t = (i + 1) / 100
            y = 25 + (-50 * math.log(t)) ** (2 / 3)
            out.append(e(-abs(y - x[1]) ** x[2] / x[0]) - t)
        return out
    if fid == 12:
        return [e(-0.1 * (i + 1) * x[0]) - e(-0.1 * (i + 1) * x[1])
                - x[2] * (e(-0.1 * (i + 1)) - e(-(i + 1))) for i in range(m)]
    if fid == 13:
        return powell_singular(x)
    if fid == 14:
        return [10 * (x[1] - x[0] ** 2), 1 - x[0], math.sqrt(90) * (x[3] - x[2] ** 2), 1 - x[2],
                math.sqrt(10) * (x[1] + x[3] - 2), (x[1] - x[3]) / math.sqrt(10)]
    if fid == 15:
        out = []
        for i in range(11):
            u = KOWALIK_U[i]
            out.append(KOWALIK_Y[i] - x[0] * (u * u + u * x[1]) / (u * u + u * x[2] + x[3]))
        return out
    if fid == 16:
        out = []
        for i in range(m):
            t = (i + 1) / 5
            out.append((x[0] + t * x[1] - e(t)) ** 2 + (x[2] + x[3] * math.sin(t) - math.cos(t)) ** 2)
        return out
    if fid == 17:
        return [OSBORNE1_Y[i] - (x[0] + x[1] * e(-10 * i * x[3]) + x[2] * e(-10 * i * x[4]))
                for i in range(33)]
    if fid == 18:
        out = []
        for i in range(m):
            t = 0.1 * (i + 1)
            y = e(-t) - 5 * e(-10 * t) + 3 * e(-4 * t)
            out.append(x[2] * e(-t * x[0]) - x[3] * e(-t * x[1]) + x[5] * e(-t * x[4]) - y)
        return out
    if fid == 19:
        out = []
        for i in range(65):
            t = i / 10
            out.append(OSBORNE2_Y[i] - (x[0] * e(-t * x[4]) + x[1] * e(-(t - x[8]) ** 2 * x[5])
                                        + x[2] * e(-(t - x[9]) ** 2 * x[6])
                                        + x[3] * e(-(t - x[10]) ** 2 * x[7])))
        return out
    if fid == 20:
        out = []
        for i in range(29):
            t = (i + 1) / 29
            s1 = sum(j * x[j] * t ** (j - 1) for j in range(1, n))
            s2 = sum(x[j] * t ** j for j in range(n))
            out.append(s1 - s2 * s2 - 1)
        return out + [x[0], x[1] - x[0] ** 2 - 1]
    if fid == 21:
        out = []
        for i in range(n // 2):
            out += [10 * (x[2 * i + 1] - x[2 * i] ** 2), 1 - x[2 * i]]
        return out
    if fid == 22:
        out = []
        for i in range(n // 4):
            out += powell_singular(x[4 * i:4 * i + 4])
        return out
    if fid == 23:
        a = math.sqrt(1e-5)
        return [a * (xi - 1) for xi in x] + [sum(v * v for v in x) - 0.25]
    if fid == 24:
        a = math.sqrt(1e-5)
        out = [x[0] - 0.2]
        for i in range(1, n):
            y = e((i + 1) / 10) + e(i / 10)
            out.append(a * (e(x[i] / 10) + e(x[i - 1] / 10) - y))
        for i in range(n, 2 * n - 1):
            out.append(a * (e(x[i - n + 1] / 10) - e(-0.1)))
        out.append(sum((n - j) * x[j] ** 2 for j in range(n)) - 1)
        return out
    if fid == 25:
        s = sum((j + 1) * (x[j] - 1) for j in range(n))
        return [xi - 1 for xi in x] + [s, s * s]
    if fid == 26:
        sc = sum(math.cos(v) for v in x)
        return [n - sc + (i + 1) * (1 - math.cos(x[i])) - math.sin(x[i]) for i in range(n)]
    if fid == 27:
        s = sum(x)
        out = [x[i] + s - (n + 1) for i in range(n - 1)]
        p = 1.0
        for v in x:
            p *= v
        return out + [p - 1]
    if fid in (28, 29):
        h = 1 / (n + 1)
        t = [(j + 1) * h for j in range(n)]
        out = []
        for i in range(n):
            if fid == 28:
                xm = x[i - 1] if i > 0 else 0.0
                xp = x[i + 1] if i + 1 < n else 0.0
                out.append(2 * x[i] - xm - xp + h * h * (x[i] + t[i] + 1) ** 3 / 2)
            else:
                s1 = sum(t[j] * (x[j] + t[j] + 1) ** 3 for j in range(i + 1))
                s2 = sum((1 - t[j]) * (x[j] + t[j] + 1) ** 3 for j in range(i + 1, n))
                out.append(x[i] + h * ((1 - t[i]) * s1 + t[i] * s2) / 2)
        return out
    if fid == 30:
        return [(3 - 2 * x[i]) * x[i] - (x[i - 1] if i > 0 else 0.0)
                - 2 * (x[i + 1] if i + 1 < n else 0.0) + 1 for i in range(n)]
    if fid == 31:
        out = []
        for i in range(n):
            lo, hi = max(0, i - 5), min(n - 1, i + 1)
            s = sum(x[j] * (1 + x[j]) for j in range(lo, hi + 1) if j != i)
            out.append(x[i] * (2 + 5 * x[i] ** 2) + 1 - s)
        return out
    if fid == 32:
        s = sum(x) * 2 / m
        return [(x[i] if i < n else 0.0) - s - 1 for i in range(m)]
    if fid == 33:
        s = sum((j + 1) * x[j] for j in range(n))
        return [(i + 1) * s - 1 for i in range(m)]
    if fid == 34:
        s = sum((j + 1) * x[j] for j in range(1, n - 1))
        return [-1.0 if i in (0, m - 1) else i * s - 1 for i in range(m)]
    if fid == 35:
        f = [0.0] * m
        for xj in x:
            y = 2 * xj - 1
            t0, t1 = 1.0, y
            for i in range(m):
                f[i] += t1 / n
                t0, t1 = t1, 2 * y * t1 - t0
        for i in range(m):
            k = i + 1
            if k % 2 == 0:
                f[i] += 1 / (k * k - 1)
        return f
    raise KeyError("no MGH function %d" % fid)


def main():
    params, results = sys.argv[-2], sys.argv[-1]
    with open("case.json") as f:
        case = json.load(f)
    x, m = read_params(params)
    try:
        if case["kind"] == "nist":
            r = nist_residuals(case, x)
        else:
            r = mgh(case["id"], x, case["m"])
        # A negative base to a fractional power gives a complex number in Python.
        r = [v if isinstance(v, float) and math.isfinite(v) else float("nan") for v in r]
    except (OverflowError, ZeroDivisionError, ValueError):  # math range/domain errors
        r = [float("nan")] * m
    r = [0.0 if (v != 0 and abs(v) < TINY) else v for v in r]
    with open("calls.log", "a") as f:
        f.write(json.dumps(x) + "\n")
    with open(results, "w") as f:
        for v in r:
            f.write(repr(v) + "\n")


if __name__ == "__main__":
    main()
