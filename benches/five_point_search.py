#!/usr/bin/env python3
"""Which five sample points reproduce the paper's printed plane?

The paper (Figure 3) gives, for cell [0, 1] x [0, 1] km at h = 10 km, b/a = 0.5:
a = b = -2.246831e-6, c = -d = -6.910890e-7 (per km/h), e = 1.001382e-4.
a = b with c = -d is what a design symmetric under (x, y, vx, vy) -> (y, x, -vy, -vx) gives,
so this searches every such design of five points on the cell's 3 x 3 grid with the 8
headings 0, 45, ..., 315 degrees, at several speeds, and prints the closest. The winner is
uavmilp's default `risk::fit::FIVE_POINTS`. Plain Python 3, no packages; about a minute.
"""
import itertools
import math

H, RATIO = 10.0, 0.5
PAPER = (-2.246831e-6, -2.246831e-6, -6.910890e-7, 6.910890e-7, 1.001382e-4)


def detection(x, y, vx, vy):
    r2 = x * x + y * y + H * H
    s2 = vx * vx + vy * vy
    c2 = 0.0 if s2 == 0 else min(1.0, (x * vx + y * vy) ** 2 / (r2 * s2))
    return math.sqrt(1 - c2 + RATIO * RATIO * c2) / r2 ** 2


def solve(a, b):
    n = len(b)
    m = [row[:] + [v] for row, v in zip(a, b)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(m[r][c]))
        if abs(m[p][c]) < 1e-12:
            return None
        m[c], m[p] = m[p], m[c]
        for r in range(c + 1, n):
            f = m[r][c] / m[c][c]
            for j in range(c, n + 1):
                m[r][j] -= f * m[c][j]
    x = [0.0] * n
    for r in range(n - 1, -1, -1):
        x[r] = (m[r][n] - sum(m[r][j] * x[j] for j in range(r + 1, n))) / m[r][r]
    return x


def mirror(point):
    (x, y), heading = point
    th = math.radians(heading)
    return (y, x), round(math.degrees(math.atan2(-math.cos(th), -math.sin(th)))) % 360


grid = [(fx, fy) for fx in (0, 0.5, 1) for fy in (0, 0.5, 1)]
candidates = [(p, h) for p in grid for h in range(0, 360, 45)]
fixed = [c for c in candidates if mirror(c) == c]
pairs = []
for c in candidates:
    m = mirror(c)
    if m != c and (m, c) not in pairs:
        pairs.append((c, m))
designs = []
for n_fixed in (1, 3, 5):
    for f in itertools.combinations(fixed, n_fixed):
        for pr in itertools.combinations(pairs, (5 - n_fixed) // 2):
            designs.append(list(f) + [q for pq in pr for q in pq])

results = []
for speed_kmh in (0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 3.0, 144.0):
    for design in designs:
        rows, values = [], []
        for (x, y), heading in design:
            th = math.radians(heading)
            vx, vy = speed_kmh * math.cos(th), speed_kmh * math.sin(th)
            rows.append([x, y, vx, vy, 1.0])
            values.append(detection(x, y, vx, vy))
        plane = solve(rows, values)
        if plane is not None:
            score = sum(((p - q) / abs(q)) ** 2 for p, q in zip(plane, PAPER))
            results.append((score, speed_kmh, design, plane))
results.sort(key=lambda r: r[0])
print(f"{len(designs)} symmetric designs x 9 speeds")
for score, speed, design, plane in results[:5]:
    print(f"score {score:.2e} at {speed} km/h: {design}")
    print("   a, b, c, d (per km/h), e =", ", ".join(f"{v:.4e}" for v in plane))
